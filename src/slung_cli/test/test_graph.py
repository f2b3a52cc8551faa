"""The closed loop through ROS: a short composed lockstep run, the bag it leaves, repeatability."""

from __future__ import annotations

import json

import matplotlib.image
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest

from slung_bringup.core.bagio import read_bag
from slung_cli.main import main as slung
from slung_cli.testing import (
    WITHOUT_SENSING,
    assert_same_estimates,
    comparable,
    estimates,
    run_arguments,
)


def stamp(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def assert_figure(path, shape):
    """Check that a PNG has ``shape`` (rows, columns) pixels and is not blank."""
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == shape
    assert (image[..., :3].std(axis=(0, 1)) > 0.01).all()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    outs = []
    for name in ("a", "b"):
        out = base / name
        assert slung(run_arguments("thesis_step", out, settings=["duration=3", "seed=3"])) == 0
        outs.append(out)
    return outs


def test_the_drone_climbs_and_holds(runs):
    summary = json.loads((runs[0] / "summary.json").read_text())
    assert summary["missed_steps"] == 0 and summary["sim_time_s"] == pytest.approx(3.0)
    assert not list(runs[0].glob("*.png"))  # --no-figures: the summary and the report only
    assert "report.md" in {p.name for p in runs[0].iterdir()}
    z = summary["payload"]["z"]  # the 0.2 m climb from hover at 1.1 m
    assert z["steady_state_error_m"] < 0.01 and z["overshoot_pct"] < 10.0
    assert (
        summary["tracker"]["frames"] >= 29
        and summary["tracker"]["valid"] == summary["tracker"]["frames"]
    )
    # the summary's counts and identity agree with the bag itself, read independently of it
    counts = {}
    for item in read_bag(runs[0] / "bag"):
        counts[item.topic] = counts.get(item.topic, 0) + 1
    assert summary["tracker"]["frames"] == counts["/slung/payload/detection"]
    assert summary["estimation"]["estimates"] == counts["/slung/estimate"]
    assert summary["scenario"] == "thesis_step" and summary["controller"] == "io"
    assert summary["seed"] == 3 and summary["cable_slack_events"] == 0
    assert summary["bag"] == str(runs[0] / "bag")
    assert 0.0 < summary["max_swing_deg"] < 5.0  # a 0.2 m climb barely swings the payload


def test_bag_reads_back_completely_with_rosbags_and_mcap_ros2(runs):
    bag = runs[0] / "bag"
    by_rosbags = {}
    for item in read_bag(bag):
        by_rosbags[item.topic] = by_rosbags.get(item.topic, 0) + 1
    mcap_files = list(bag.glob("*.mcap"))
    assert len(mcap_files) == 1
    by_mcap = {}
    with open(mcap_files[0], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages():
            assert decoded is not None
            by_mcap[channel.topic] = by_mcap.get(channel.topic, 0) + 1
    assert by_rosbags == by_mcap
    assert by_rosbags["/slung/imu"] >= 3000 and by_rosbags["/slung/motor_cmd"] >= 2999
    import yaml

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    types = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type"]
        for t in meta["topics_with_message_count"]
    }
    assert types["/slung/state"] == "slung_msgs/msg/SlungState"


def test_same_seed_same_summary(runs):
    a, b = (comparable(json.loads((r / "summary.json").read_text())) for r in runs)
    assert a == b


def test_report_rebuilds_from_the_bag(runs, tmp_path):
    assert slung(["report", str(runs[0] / "bag"), "--out", str(tmp_path)]) == 0
    original = json.loads((runs[0] / "summary.json").read_text())
    rebuilt = json.loads((tmp_path / "summary.json").read_text())
    assert rebuilt == original
    assert (tmp_path / "report.md").read_text().count("thesis Table 7.1") == 1
    assert_figure(tmp_path / "payload_x.png", (360, 720))


def test_isolated_run_resolves_every_node_like_ros2_run(tmp_path):
    assert (
        slung(run_arguments("thesis_step", tmp_path, "--isolated", settings=["duration=1.5"])) == 0
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["missed_steps"] == 0 and summary["sim_time_s"] == pytest.approx(1.5)


def test_every_layout_gives_the_same_summary_and_estimates_for_the_same_seed(tmp_path):
    """Lockstep makes the numbers independent of how the nodes are spread over processes.

    The whole graph, sensing chain and EKF included, composed, split (loop | sensing +
    recording) and isolated: the same summary, and the same estimates to 1e-9.
    """
    summaries, streams = [], []
    for layout in ("composed", "split", "isolated"):
        out = tmp_path / layout
        settings = ["duration=3", "seed=4"]
        assert slung(run_arguments("thesis_step", out, f"--{layout}", settings=settings)) == 0
        summaries.append(comparable(json.loads((out / "summary.json").read_text())))
        streams.append(estimates(out / "bag"))
    assert summaries[0]["sim_time_s"] == pytest.approx(3.0)
    assert summaries[0]["tracker"]["valid"] >= 29
    assert summaries[1] == summaries[0]
    assert summaries[2] == summaries[0]
    assert_same_estimates(streams[0], streams[1], minimum=250)
    assert_same_estimates(streams[0], streams[2], minimum=250)
    assert len(streams[1]) == len(streams[2]) == len(streams[0])


def test_bad_override_fails_cleanly(tmp_path, capsys):
    assert slung(run_arguments("thesis_step", tmp_path, settings=["plant.cable_length=-1"])) == 2
    assert "cable_length" in capsys.readouterr().err


def test_a_parameter_no_node_declares_is_an_error_not_silently_ignored(tmp_path, capsys):
    assert slung(run_arguments("thesis_step", tmp_path, settings=["controller.x_kpp=2"])) == 2
    assert "x_kpp" in capsys.readouterr().err


def test_smc_flies_the_graph_and_reports_chattering(tmp_path):
    assert (
        slung(
            [
                "run",
                "thesis_step",
                "--set",
                "controller.mode=smc",
                "--set",
                "duration=2",
                *WITHOUT_SENSING,
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["controller"] == "smc" and summary["missed_steps"] == 0
    # total variation per second of the torque commands, recomputed from the bag's wrench_cmd
    torque = np.array(
        [
            (
                stamp(m.msg.header),
                m.msg.wrench.torque.x,
                m.msg.wrench.torque.y,
                m.msg.wrench.torque.z,
            )
            for m in read_bag(tmp_path / "bag", ["/slung/wrench_cmd"])
        ]
    )
    torque = torque[np.argsort(torque[:, 0], kind="stable")]
    expected = np.abs(np.diff(torque[:, 1:], axis=0)).sum(axis=0) / (torque[-1, 0] - torque[0, 0])
    variation = summary["chattering"]["torque_total_variation_per_s"]
    assert [variation[a] for a in ("roll", "pitch", "yaw")] == pytest.approx(expected, rel=0.01)
    assert min(expected) > 0.0
