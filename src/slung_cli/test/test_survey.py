"""The survey from plan to traces: the planned lawnmower, a terrain run, the exported formats.

Facts checked: the plan's lines lie spacing apart across the area and are flown at the asked
speed, its speed changes stay within the acceleration limit, a geodetic area plans the same
lawnmower as its map rectangle; a short seeded run over a slope holds the antenna at its height
above the ground (against the plant's truth) on the ground the VLP-16 senses; each exported
file, read by its consumer's own reader (readgssi for the DZG, ImpDAR for the MALÅ COR and the
kinematic csv), gives the bag's antenna positions back to a millimetre, and the NMEA checksums
are pynmea2's.
"""

from __future__ import annotations

import datetime
import math

import numpy as np
import pytest
import yaml

from slung_analysis.core.series import load_series
from slung_bringup.core.scenario import load_scenario
from slung_cli.main import main as slung
from slung_cli.testing import run_arguments
from slung_control.core.survey_plan import SurveySpec, plan_survey
from slung_model.geodesy import Datum
from slung_model.terrain import terrain_from_parameters
from slung_survey.core.formats import georeference, write_traces
from slung_survey.core.geoid import undulation
from slung_survey.core.traces import trace_table

DATUM = Datum(46.5197, 6.5657, 422.3)  # Lake Geneva's shore: 372 m above sea level, N = 50.3 m
START = datetime.datetime(2026, 6, 1, 12, 0, 0, tzinfo=datetime.timezone.utc)


def test_the_lines_are_spacing_apart_flown_at_speed_within_the_acceleration_limit():
    spec = SurveySpec(area=((0, 0), (6, 0), (6, 3), (0, 3)), spacing=1.0, speed=1.0)
    plan = plan_survey(spec)
    assert [s[0][1] for s in plan.segments] == pytest.approx([0.5, 1.5, 2.5])
    assert [s[0][0] for s in plan.segments] == pytest.approx([0.0, 6.0, 0.0])  # alternating
    w = plan.waypoints
    dt = np.diff(w[:, 0])
    speed = np.linalg.norm(np.diff(w[:, 1:3], axis=0), axis=1) / dt
    for t_on, t_off, _ in plan.lines:
        on = (w[:-1, 0] >= t_on) & (w[1:, 0] <= t_off)
        assert speed[on] == pytest.approx(1.0, abs=1e-4)  # to the path sampling (2 mm)
    tangential = np.diff(speed[1:]) / dt[2:]  # from the first setpoint after the start's hold
    assert np.abs(tangential).max() <= spec.max_acceleration * 1.05
    assert speed.max() <= 1.0 + 1e-9
    assert w[0, 1:3] == pytest.approx([-1.0, 0.5])  # the first lead-in's start, held
    assert np.all(w[:, 3] == 0.5)  # the antenna's height above the ground


def test_a_geodetic_area_plans_the_lawnmower_of_its_map_rectangle():
    rectangle = ((0.0, 0.0), (6.0, 0.0), (6.0, 2.0), (0.0, 2.0))
    lat, lon, _ = DATUM.to_geodetic(*np.array([[x, y, 0.0] for x, y in rectangle]).T)
    area = " ".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(lat, lon))
    from slung_survey.survey import area_of

    polygon = area_of(None, None, area, "46.5197,6.5657,422.3")
    assert np.array(polygon) == pytest.approx(np.array(rectangle), abs=1e-6)
    geodetic, mapped = plan_survey(SurveySpec(polygon)), plan_survey(SurveySpec(rectangle))
    assert np.array(geodetic.segments) == pytest.approx(np.array(mapped.segments), abs=1e-6)


def test_a_bad_area_is_refused_with_the_reason(tmp_path, capsys):
    out = str(tmp_path / "s.yaml")
    assert slung(["survey", "plan", "--area", "0,0 1,1", "--out", out]) == 2
    assert "at least 3 vertices" in capsys.readouterr().err
    assert slung(["survey", "plan", "--area-geodetic", "46,6 46,7 47,7", "--out", out]) == 2
    assert "needs --datum" in capsys.readouterr().err


def test_a_plan_writes_what_was_given_and_shared_quantities_to_the_plant_alone(tmp_path, capsys):
    out = tmp_path / "s.yaml"
    argv = ["survey", "plan", "--rect", "0,0,4,2", "--spacing", "0.8", "--set", "cable_length=1.2"]
    assert slung([*argv, "--out", str(out)]) == 0
    data = yaml.safe_load(out.read_text())
    assert data["survey"] == {"area": [[0, 0], [4, 0], [4, 2], [0, 2]], "spacing": 0.8}
    assert data["nodes"]["plant"]["cable_length"] == 1.2
    others = {k for n, params in data["nodes"].items() if n != "plant" for k in params}
    assert "cable_length" not in others and "ground_mounds" not in others
    assert "waypoints" not in out.read_text()
    ekf = load_scenario(str(out)).node_parameters("ekf")  # at load, every node models it
    assert ekf["cable_length"] == 1.2


def test_survey_plan_help_shows_the_planners_defaults(capsys):
    assert slung(["survey", "plan", "--help"]) == 0
    shown = " ".join(capsys.readouterr().out.split())
    for name, value in (("spacing", 1.0), ("speed", 1.0), ("max-acceleration", 0.5), ("rate", 50)):
        assert f"--{name}" in shown and f"(default: {value:g})" in shown


@pytest.fixture(scope="module")
def terrain_run(tmp_path_factory):
    """Fly a seeded run of gpr_terrain to the middle of its first line (over the slope)."""
    out = tmp_path_factory.mktemp("terrain")
    assert slung(run_arguments("gpr_terrain", out, settings=["duration=9"])) == 0
    return out


def test_terrain_following_holds_the_antenna_height_over_the_slope(terrain_run):
    series = load_series(terrain_run / "bag")
    plant = series.configuration["nodes"]["plant"]
    terrain = terrain_from_parameters(plant)
    bottom = series.payload[:, 2] - 0.5 * plant["box_size"][2]
    height = bottom - terrain.height_at(series.payload[:, 0], series.payload[:, 1])
    line = (series.t > 6.0) & (series.t <= 9.0)  # on the first line, climbing the slope
    assert np.ptp(series.drone[line, 2]) > 0.2  # the drone climbed with the ground
    assert np.sqrt(np.mean((height[line] - 0.5) ** 2)) < 0.03
    assert height[series.t > 1.0].min() > 0.3
    g = series.grounds
    assert len(g) > 60  # one a scan
    # the sensed ground in map carries the drone's height (outdoors the GNSS's 1-2 cm), which
    # its σ says; the antenna's height above it does not, to the millimetre
    error = g[:, 3] - terrain.height_at(g[:, 1], g[:, 2])
    assert np.mean(np.abs(error) < 2.0 * g[:, 4]) > 0.9
    sensed = g[:, 5] - np.interp(g[:, 0], series.t, height)
    assert np.sqrt(np.mean(sensed**2)) < 0.005


def wrench_commands(bag) -> np.ndarray:
    """Return the controller's commands in stamp order (one per stamp)."""
    from slung_bringup.core.bagio import read_bag

    rows = {}
    for m in read_bag(bag, ["/slung/wrench_cmd"]):
        w, h = m.msg.wrench, m.msg.header.stamp
        rows[h.sec * 10**9 + h.nanosec] = (w.force.z, w.torque.x, w.torque.y, w.torque.z)
    return np.array([rows[k] for k in sorted(rows)])


def test_terrain_following_flies_the_same_commands_in_one_process(terrain_run, tmp_path):
    """It waits for the ground readings in lockstep: where the nodes run does not matter."""
    out = tmp_path / "composed"
    assert slung(run_arguments("gpr_terrain", out, "--composed", settings=["duration=9"])) == 0
    split, composed = wrench_commands(terrain_run / "bag"), wrench_commands(out / "bag")
    assert len(split) == 9001
    np.testing.assert_array_equal(composed, split)


@pytest.fixture(scope="module")
def exported(terrain_run):
    """Return the run's traces (20 Hz, on the line) and their files in every format."""
    table = trace_table(load_series(terrain_run / "bag"), rate=20.0)
    assert len(table) > 20
    geo = georeference(table, DATUM, START)
    formats = ["csv", "dzg", "cor", "impdar"]
    return table, dict(zip(formats, write_traces(table, formats, terrain_run, "traces", geo)))


def back_to_map(lat, lon, height, sea_level: bool = False) -> np.ndarray:
    """Return map positions of WGS-84 ones; ``sea_level``: ``height`` is above the geoid."""
    if sea_level:
        height = np.asarray(height, dtype=float) + undulation(lat, lon)
    return np.column_stack(DATUM.to_map(lat, lon, height))


def test_readgssi_reads_the_dzg_back_to_the_bags_positions(exported, readgssi):
    import pynmea2
    from readgssi import gps

    table, files = exported
    text = files["dzg"].read_text()
    for sentence in text.split():
        if sentence.startswith("$GPGGA"):
            pynmea2.parse(sentence, check=True)  # its checksum is right
    header = {"rhf_spm": 0, "rhf_sps": 20, "rhb_cdt": START.replace(tzinfo=None)}
    frame = gps.readdzg(str(files["dzg"]), "dzg", header)
    assert frame["trace"].tolist() == table.trace.tolist()
    read = back_to_map(frame["latitude"], frame["longitude"], frame["altitude"], sea_level=True)
    assert np.abs(read - table.position).max() < 1e-3


def test_readgssi_reads_a_dzg_of_more_traces_than_milliseconds(terrain_run, readgssi, tmp_path):
    """At 2000 traces/s two traces share a GGA millisecond: one record, readgssi reads it."""
    from readgssi import gps

    table = trace_table(load_series(terrain_run / "bag"), rate=2000.0)
    geo = georeference(table, DATUM, START)
    (path,) = write_traces(table, ["dzg"], tmp_path, "traces", geo)
    header = {"rhf_spm": 0, "rhf_sps": 2000, "rhb_cdt": START.replace(tzinfo=None)}
    frame = gps.readdzg(str(path), "dzg", header)  # divides by the time between records
    traces = frame["trace"].to_numpy()
    assert len(table) > 2000 and len(table) // 2 <= len(traces) < len(table)
    assert np.all(np.diff(traces) > 0)
    rows = np.searchsorted(table.trace, traces)
    read = back_to_map(frame["latitude"], frame["longitude"], frame["altitude"], sea_level=True)
    assert np.abs(read - table.position[rows]).max() < 1e-3


def test_impdar_reads_the_cor_back_to_the_bags_positions(exported):
    from impdar.lib.load.load_ramac import load_ramac

    table, files = exported
    stem = files["cor"].with_suffix("")
    header = ["SAMPLES:4", "FREQUENCY:1000.0"] + ["X:0"] * 7 + ["TIME INTERVAL:0.05"]
    header += ["X:0"] * 12 + [f"LAST TRACE:{len(table)}"]
    stem.with_suffix(".rad").write_text("\n".join(header) + "\n")
    stem.with_suffix(".rd3").write_bytes(np.zeros((len(table), 4), dtype="<i2").tobytes())
    data = load_ramac(str(stem.with_suffix(".rad")))
    read = back_to_map(data.lat, data.long, data.elev, sea_level=True)
    assert np.abs(read - table.position).max() < 1e-3


def test_impdar_reads_the_kinematic_csv_back_to_the_bags_positions(exported):
    from impdar.lib import gpslib
    from impdar.lib.NoInitRadarData import NoInitRadarData

    from slung_survey.core.formats import decimal_days

    table, files = exported
    radar = NoInitRadarData()
    radar.tnum = len(table)
    radar.data = np.zeros((2, len(table)))
    radar.trace_num = table.trace.astype(float)
    radar.decday = decimal_days(georeference(table, DATUM, START).utc)
    radar.lat, radar.long, radar.elev = (np.zeros(len(table)) for _ in range(3))
    gpslib.kinematic_gps_csv(radar, str(files["impdar"]))  # as impproc geolocate reads it
    read = back_to_map(radar.lat, radar.long, radar.elev, sea_level=True)
    assert np.abs(read - table.position).max() < 1e-3


def test_the_csv_holds_map_and_geodetic_columns_for_every_trace(exported):
    table, files = exported
    rows = np.genfromtxt(files["csv"], delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert len(rows) == len(table)
    assert rows["x_m"] == pytest.approx(table.position[:, 0], abs=1e-5)
    assert np.all(rows["line"] == 0)
    assert np.all(np.isfinite(rows["height_above_ground_m"]))
    read = back_to_map(rows["latitude_deg"], rows["longitude_deg"], rows["height_m"])
    assert np.abs(read - table.position).max() < 1e-3
    assert math.isclose(rows["time_s"][1] - rows["time_s"][0], 0.05, abs_tol=1e-4)


def test_a_tighter_turn_keeps_its_radius_and_the_lines_spacing():
    spec = SurveySpec(area=((0, 0), (6, 0), (6, 2), (0, 2)), spacing=1.0, turn_radius=0.25)
    plan = plan_survey(spec)
    w = plan.waypoints
    turning = (w[:, 0] > plan.lines[0][1]) & (w[:, 0] < plan.lines[1][0])
    beyond = w[turning, 1].max() - 6.0  # past the first line's end: lead-out and the turn
    assert beyond == pytest.approx(plan.lead_in + 0.25, abs=0.01)
    speed = np.linalg.norm(np.diff(w[:, 1:3], axis=0), axis=1) / np.diff(w[:, 0])
    assert speed[turning[1:]].min() == pytest.approx(math.sqrt(0.5 * 0.25), rel=0.05)
    with pytest.raises(ValueError, match="turn_radius"):
        plan_survey(SurveySpec(area=spec.area, spacing=1.0, turn_radius=0.6))
