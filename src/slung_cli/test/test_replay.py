"""Replay: a recorded run through the estimator core offline equals the ekf node's output."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml

from slung_bringup.core.bagio import read_bag
from slung_cli.main import main as slung
from slung_cli.testing import assert_same_estimates, estimates, run_arguments
from slung_experiments.robustness import RMS_TARGET_M, Case, filter_overrides
from slung_experiments.tune_ekf import (
    load_run,
    measured_noise,
    ring_noise,
    ring_samples,
    ring_table,
)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    assert slung(run_arguments("thesis_step", out, settings=["duration=3"])) == 0
    return out / "bag"


def replay(bag, out, *options: str) -> int:
    """Return the exit code of ``slung replay BAG --out OUT OPTIONS`` (no figures)."""
    return slung(["replay", str(bag), "--out", str(out), "--no-figures", *options])


def test_offline_replay_gives_the_nodes_estimates(recorded, tmp_path):
    assert replay(recorded, tmp_path) == 0
    assert_same_estimates(estimates(recorded), estimates(tmp_path / "bag"))
    truth_topics = {m.topic for m in read_bag(tmp_path / "bag", ["/slung/state"])}
    assert truth_topics == {"/slung/state"}


def test_reading_a_topic_the_bag_does_not_hold_yields_nothing(recorded):
    """A missing topic must not read as all (rosbags reads every connection when given none)."""
    assert list(read_bag(recorded, ["/no/such/topic"])) == []
    states = sum(1 for _ in read_bag(recorded, ["/slung/state"]))
    assert states == 301  # 100 Hz for 3 s, t = 0 included


def test_replay_with_other_parameters_changes_the_estimates(recorded, tmp_path):
    assert replay(recorded, tmp_path, "--set", "ekf.payload_noise=[1e-3, 1e-3]") == 0
    a, b = estimates(recorded), estimates(tmp_path / "bag")
    assert not np.allclose(a[-1].covariance, b[len(a) - 1].covariance)


def test_a_truncated_bag_replays_what_is_readable(recorded, tmp_path, capsys):
    damaged = tmp_path / "damaged"
    shutil.copytree(recorded, damaged)
    (damaged / "metadata.yaml").unlink()
    mcap = next(damaged.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    out = tmp_path / "out"
    assert slung(["replay", str(damaged), "--out", str(out), "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "damaged bag " in err
    assert len(estimates(out / "bag")) > 50


def test_unreadable_input_is_a_clear_error(tmp_path, capsys):
    empty = tmp_path / "nothing"
    empty.mkdir()
    assert slung(["replay", str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "no .mcap" in capsys.readouterr().err
    assert slung(["replay", str(tmp_path / "missing")]) == 2
    assert slung(["replay", str(empty), "--set", "ekf.bogus=1"]) == 2


def test_bag_play_feeds_the_ekf_node_which_gives_the_offline_estimates(recorded, tmp_path):
    """The same bag through DDS into the ekf node itself, and through the core offline."""
    from rclpy.parameter import Parameter

    from slung_bringup.nodes.player import PlayerNode
    from slung_estimation.nodes.ekf import EkfNode
    from slung_msgs.msg import SlungEstimate
    from slung_ros.qos import LOCKSTEP_QOS
    from slung_ros.testing import RosHarness

    # Through DDS the topics may be taken out of step with each other (more so on a loaded
    # machine); a lag longer than that skew makes the order irrelevant. Both sides use it.
    assert replay(recorded, tmp_path, "--set", "ekf.lag=1.0") == 0
    offline = estimates(tmp_path / "bag")
    ros = RosHarness()
    try:
        ros.add(
            EkfNode(
                context=ros.context,
                parameter_overrides=[
                    Parameter("use_sim_time", value=True),
                    Parameter("lag", value=1.0),
                ],
            )
        )
        live: list[SlungEstimate] = []
        ros.probe.create_subscription(SlungEstimate, "/slung/estimate", live.append, LOCKSTEP_QOS)
        player = ros.add(
            PlayerNode(
                context=ros.context,
                parameter_overrides=[
                    Parameter("bag", value=str(recorded)),
                    Parameter("rate", value=1.0),
                    Parameter("start_delay", value=1.0),
                    Parameter("exclude", value=["/slung/estimate", "/slung/payload/relative"]),
                ],
            )
        )
        assert ros.spin_until(lambda: player.done.done(), 60.0)
        # the node works off its backlog (on a loaded machine, seconds after the player ends)
        ros.spin_until(lambda: len(live) > 150, 60.0)
    finally:
        ros.close()
    assert len(live) > 150  # the last lag (1 s) of a 3 s bag stays queued in the node
    for i, (a, b) in enumerate(zip(live, offline)):
        assert (a.header.stamp.sec, a.header.stamp.nanosec) == (
            b.header.stamp.sec,
            b.header.stamp.nanosec,
        ), i
        assert np.allclose(a.state, b.state, rtol=0, atol=1e-9), (
            i,
            a.header.stamp,
            np.abs(np.array(a.state) - b.state).max(),
        )


def test_tune_ekf_fits_w_for_a_consistent_nees_on_a_run_it_has_not_seen(recorded, tmp_path):
    held_out = tmp_path / "other"
    assert (
        slung(
            [
                "run",
                "thesis_step",
                "--set",
                "duration=3",
                "--set",
                "seed=7",
                "--composed",
                "--no-figures",
                "--out",
                str(held_out),
            ]
        )
        == 0
    )
    out = tmp_path / "ekf_noise.yaml"
    assert (
        slung(["tune-ekf", str(recorded), "--test", str(held_out / "bag"), "--out", str(out)]) == 0
    )
    report = json.loads(out.with_suffix(".json").read_text())
    [run] = report["runs"]
    base, fitted = run["base"]["nees_in_95_pct"], run["fitted"]["nees_in_95_pct"]
    assert base > 99.0  # the thesis's W: the covariance far larger than the error
    assert abs(fitted - 95.0) < abs(base - 95.0) and 90.0 <= fitted <= 99.0
    # R of the mocap is measured from the bags: the plant's own noise σ² (an independent number)
    sigma = recorded_parameter(recorded, "plant", "mocap_position_noise")
    assert report["measurement_noise"]["pose_noise"] == pytest.approx([sigma**2] * 3, rel=0.15)
    # the written file, given to slung replay, flies what the report says (another code path:
    # the replay's bag and summary, not the fit's in-memory estimates)
    params = yaml.safe_load(out.read_text())["/**/ekf"]["ros__parameters"]
    assert params["input_noise"] == pytest.approx(
        [report["scale"] * w for w in report["base_input_noise"]]
    )
    replayed = tmp_path / "replayed"
    sets = [f"ekf.{k}={params[k]}" for k in ("input_noise", "pose_noise", "payload_noise")]
    assert (
        slung(
            [
                "replay",
                str(held_out / "bag"),
                "--out",
                str(replayed),
                "--no-figures",
                *[a for s in sets for a in ("--set", s)],
            ]
        )
        == 0
    )
    summary = json.loads((replayed / "summary.json").read_text())
    assert summary["estimation"]["nees_in_95_pct"] == pytest.approx(fitted, abs=0.5)


def test_tune_ekf_measures_the_accelerometer_as_the_plant_made_it(recorded):
    """The accelerometer's R of ``tune-ekf --accelerometer``: z less the model at the truth.

    Vertically that is the IMU's own noise σ² (the attitude's error hardly turns the 1 g along
    z); horizontally the attitude's share is added: its error tilts the measured specific force
    and the thrust's direction of the input: σ_att² (|f|² + (T / M)²), at hover |f| = g and
    T = (M + m) g (this run takes off, with more thrust: up to a few times that).
    """
    noise = measured_noise([load_run(recorded)], accelerometer=True)["accel_noise"]
    plant = {
        name: recorded_parameter(recorded, "plant", name)
        for name in ("imu_accel_noise", "imu_orientation_noise", "drone_mass", "payload_mass")
    }
    sigma, attitude = plant["imu_accel_noise"], plant["imu_orientation_noise"]
    assert noise[2] == pytest.approx(sigma**2, rel=0.25)
    g = 9.81
    thrust_over_mass = (plant["drone_mass"] + plant["payload_mass"]) * g / plant["drone_mass"]
    tilt = attitude**2 * (g**2 + thrust_over_mass**2)
    for horizontal in noise[:2]:
        assert sigma**2 + tilt < horizontal < sigma**2 + 3.0 * tilt


@pytest.mark.parametrize("phase_noise", [0.0, 0.05, 0.1])
def test_tune_ekf_recovers_a_known_ring_phase_noise(phase_noise):
    # detections of an ideal ring quantizer (the centroid at the cell centre), seen with a known
    # phase noise, 1 mm white noise on top: the held-out likelihood finds the phase noise (a
    # 20-bin table cannot draw a sharp edge, so a little blur of its own is expected at 0)
    from slung_estimation.core.quantization import RingQuantization

    rng = np.random.default_rng(3)
    ideal = RingQuantization(tuple(0.5 - (np.arange(200) + 0.5) / 200))
    phase = rng.uniform(-3.0, 3.0, 2000)
    spacing = np.full(2000, 0.035)
    seen = phase + rng.normal(0.0, phase_noise, 2000)
    error = spacing * ideal.error(seen) + rng.normal(0.0, 1e-3, 2000)
    fitted, _ = ring_noise({"ring": phase, "spacing": spacing, "base_x": error})
    assert fitted == pytest.approx(phase_noise, abs=0.02)


def test_the_ring_noise_search_finds_the_full_grids_best():
    """The coarse-to-fine search over r against every (σ_n, r) of the grid, summed directly."""
    from slung_estimation.core.quantization import RingQuantization, normal_quadrature
    from slung_experiments.tune_ekf import (
        PHASE_NOISE_GRID,
        WHITE_VARIANCE_GRID,
        ring_noise,
        ring_table,
    )

    rng = np.random.default_rng(5)
    ideal = RingQuantization(tuple(0.5 - (np.arange(200) + 0.5) / 200))
    phase, spacing = rng.uniform(-3.0, 3.0, 400), np.full(400, 0.035)
    error = spacing * ideal.error(phase + rng.normal(0.0, 0.07, 400))
    samples = {"ring": phase, "spacing": spacing, "base_x": error + rng.normal(0, 2e-3, 400)}
    nodes, weights = normal_quadrature(4.0, 81)
    folds = [{k: v[:200] for k, v in samples.items()}, {k: v[200:] for k, v in samples.items()}]
    total = np.zeros((len(PHASE_NOISE_GRID), len(WHITE_VARIANCE_GRID)))
    for fit, held_out in (folds, folds[::-1]):
        table = RingQuantization(tuple(ring_table(fit)))
        for i, sigma in enumerate(PHASE_NOISE_GRID):
            mean = held_out["spacing"][:, None] * table.error(
                held_out["ring"][:, None] + sigma * nodes
            )
            for j, r in enumerate(WHITE_VARIANCE_GRID):
                density = np.exp(-0.5 * (held_out["base_x"][:, None] - mean) ** 2 / r)
                total[i, j] += np.log(density @ weights / np.sqrt(2 * np.pi * r) + 1e-300).sum()
    i, j = np.unravel_index(np.argmax(total), total.shape)
    assert ring_noise(samples) == (PHASE_NOISE_GRID[i], WHITE_VARIANCE_GRID[j])


def recorded_parameter(bag, node: str, name: str):
    """Return a node's parameter as the bag's recorded configuration holds it."""
    from slung_analysis.core.series import load_series

    return load_series(bag).configuration["nodes"][node][name]


def test_the_disturbance_filter_holds_in_wind_and_model_error_where_the_thesis_filter_fails(
    tmp_path,
):
    # the envelope's heavy corners: payload 25 % heavier, damping 5x, in calm air and in a 2 m/s
    # wind with gusts of 1 m/s and drag on both bodies; the EKF is told the nominal model
    windy, calm = Case(1.25, 5.0, 2.0, 1.0), Case(1.25, 5.0, 0.0, 0.0)
    results = {}
    for case, name in ((windy, "thesis"), (windy, "outdoor"), (calm, "outdoor")):
        out = tmp_path / case.name / name
        sets = ["duration=8", *case.overrides(), *filter_overrides(name)]
        assert slung(run_arguments("thesis_step", out, settings=sets)) == 0
        results[case, name] = json.loads((out / "summary.json").read_text())["estimation"]
    ours, thesis = results[windy, "outdoor"], results[windy, "thesis"]
    for axis, target in RMS_TARGET_M.items():
        assert ours["payload_rel_rms_m"][axis] <= target, (axis, ours)
    # in wind the thesis filter is overconfident (the model error is not in its P); ours covers
    # most of it
    assert thesis["nees_in_95_pct"] < 65.0
    assert (
        ours["nees_in_95_pct"] >= 88.0 and ours["nees_in_95_pct"] > thesis["nees_in_95_pct"] + 25
    )
    # with the mass and damping wrong but calm air, its σ covers its error, and no longer by far:
    # the accelerometer measures the drone's unknown force (96.8 % on this flight; 99.9 %
    # without it)
    assert 93.0 <= results[calm, "outdoor"]["nees_in_95_pct"] <= 98.0, results[calm, "outdoor"]
    # the augmented filter replays as the node ran it
    assert (
        slung(
            [
                "replay",
                str(tmp_path / windy.name / "outdoor" / "bag"),
                "--out",
                str(tmp_path / "re"),
                "--no-figures",
            ]
        )
        == 0
    )
    assert_same_estimates(
        estimates(tmp_path / windy.name / "outdoor" / "bag"), estimates(tmp_path / "re" / "bag")
    )
    # the same flight with the detections taken for white noise (the ring table zeroed, R as the
    # bags' x error measured without it): less accurate and overconfident in x
    white = tmp_path / "white"
    sets = ["ekf.ring_error=" + str([0.0] * 20), "ekf.payload_noise=[2.0e-5,4.1e-6]"]
    bag = str(tmp_path / windy.name / "outdoor" / "bag")
    args = [a for s in sets for a in ("--set", s)]
    assert slung(["replay", bag, "--out", str(white), "--no-figures", *args]) == 0
    white_summary = json.loads((white / "summary.json").read_text())["estimation"]
    assert white_summary["payload_rel_rms_m"]["x"] > ours["payload_rel_rms_m"]["x"]
    assert white_summary["nees_in_95_pct"] < ours["nees_in_95_pct"]
    # the ring quantization slung tune-ekf --ring-quantization fits, on these two flights: inside
    # a ring cell the centroid stays while the payload moves (an error slope of −1 ring spacing
    # per spacing, −1/20 a bin), and the x error it leaves is a fraction of the raw one
    runs = [load_run(tmp_path / case.name / "outdoor" / "bag") for case in (windy, calm)]
    table = ring_table(ring_samples(runs))
    assert np.median(np.diff(table)) == pytest.approx(-1 / 20, abs=0.01)
    raw, left = (measured_noise(runs, t)["payload_noise"][0] for t in (None, table))
    assert left < 0.3 * raw
