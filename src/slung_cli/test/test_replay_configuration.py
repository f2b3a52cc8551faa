"""A bag carries its run's configuration: replay and report take it from there.

Facts checked: a run with a non-default cable length, masses, sensor noise and seed replays,
with no ``--set``, to the ekf node's own estimates within 1e-9 (with the defaults it would not);
a bag recorded elsewhere, without that record, replays with the defaults and says so; ``--remap``
feeds topics named otherwise, and clouds without detections are tracked anew, to the same
estimates.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from slung_bringup.core.bagio import BagWriter, read_bag, read_raw
from slung_bringup.core.configuration import bag_configuration
from slung_cli.main import main as slung
from slung_cli.testing import assert_same_estimates, estimates, run_arguments

NON_DEFAULT = [
    "--set",
    "cable_length=0.9",
    "--set",
    "payload_mass=0.22",
    "--set",
    "drone_mass=1.15",
    "--set",
    "plant.mocap_position_noise=0.002",
    "--set",
    "seed=5",
    "--set",
    "duration=3",
]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("nondefault")
    assert slung(run_arguments("thesis_step", out, *NON_DEFAULT)) == 0
    return out / "bag"


def test_the_bag_holds_every_nodes_resolved_parameters(recorded):
    config = bag_configuration(recorded)
    nodes = config["nodes"]
    assert config["scenario"]["seed"] == 5 and config["scenario"]["duration"] == 3.0
    assert nodes["plant"]["cable_length"] == 0.9 and nodes["ekf"]["cable_length"] == 0.9
    assert nodes["ekf"]["payload_mass"] == 0.22 and nodes["controller"]["drone_mass"] == 1.15
    assert nodes["plant"]["mocap_position_noise"] == 0.002 and nodes["plant"]["seed"] == 5
    assert nodes["ekf"]["lag"] == 0.15  # defaults are written out too
    latched = [m.msg.data for m in read_bag(recorded, ["/slung/parameters"])]
    assert len(latched) == 1 and yaml.safe_load(latched[0]) == config


def test_replay_without_set_reproduces_the_nodes_estimates(recorded, tmp_path, capsys):
    assert slung(["replay", str(recorded), "--out", str(tmp_path), "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "cable_length=0.9" in err and "payload_mass=0.22" in err  # it says what it took
    assert_same_estimates(estimates(recorded), estimates(tmp_path / "bag"))


def copy_bag(source, target, rename=None, drop=()):
    """Copy a bag's messages without its configuration, renaming and dropping topics."""
    rename = rename or {}
    writer = BagWriter(target)
    for topic, msgtype, log_ns, raw in read_raw(source):
        if topic in drop or topic == "/slung/parameters":
            continue
        topic = rename.get(topic, topic)
        if topic not in writer.counts:
            writer.add_topic(topic, msgtype)
        writer.write(topic, log_ns, raw)
    writer.close()


def test_a_bag_without_configuration_uses_the_defaults_and_warns(recorded, tmp_path, capsys):
    foreign = tmp_path / "foreign"
    copy_bag(recorded, foreign)
    assert slung(["replay", str(foreign), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    assert "carries no run configuration" in capsys.readouterr().err
    default = estimates(tmp_path / "out" / "bag")
    node = estimates(recorded)
    last = min(len(node), len(default)) - 1  # a wrong cable length may also change the count
    assert not np.allclose(node[last].state, default[last].state, rtol=0, atol=1e-6)


def test_remapped_topics_and_tracking_anew_give_the_same_estimates(recorded, tmp_path):
    foreign = tmp_path / "foreign"
    copy_bag(
        recorded,
        foreign,
        rename={"/slung/mocap/pose": "/vicon/drone", "/slung/lidar/points": "/velodyne_points"},
        drop=("/slung/payload/detection", "/slung/estimate", "/slung/payload/relative"),
    )
    sets = [
        "--set",
        "ekf.cable_length=0.9",
        "--set",
        "ekf.payload_mass=0.22",
        "--set",
        "ekf.drone_mass=1.15",
        "--set",
        "tracker.cable_length=0.9",
        "--set",
        "tracker.seed=7",
    ]
    out = tmp_path / "out"
    assert (
        slung(
            [
                "replay",
                str(foreign),
                "--out",
                str(out),
                *sets,
                "--remap",
                "/vicon/drone:=/slung/mocap/pose",
                "--remap",
                "/velodyne_points:=/slung/lidar/points",
            ]
        )
        == 0
    )
    # a foreign bag knows nothing of the run: its model values come from --set
    assert_same_estimates(estimates(recorded), estimates(out / "bag"))
    detections = [m.msg for m in read_bag(out / "bag", ["/slung/payload/detection"])]
    node_detections = [m.msg for m in read_bag(recorded, ["/slung/payload/detection"])]
    assert [d.valid for d in detections] == [d.valid for d in node_detections]
