"""The radar's commands on a short terrain run: radargram, georef, their refusals.

Facts checked: the radargram's file holds one trace a radar trigger, its stamps the radar's
own (not the bag's); georef places the radar's own trace numbers, with heights above sea
level by the geoid; the georeferenced folder opens in readgssi (DZT + DZG) and ImpDAR (RD3 +
COR) at the csv's positions; the bag's scene draws the pipes where the scenario buries them;
traces outside the bag, a table that is not the file's and a missing gprMax
are refused with exit 2; a chunk gprMax fails on leaves no radar file, and the rerun solves that
chunk alone, to the same traces.
"""

from __future__ import annotations

import json
import shutil
import sys

import numpy as np
import pytest

from slung_cli.main import main as slung
from slung_cli.testing import run_arguments
from slung_survey.core.radar_files import read_trace_table
from slung_survey.core.radar_run import gprmax_available

pytestmark = pytest.mark.skipif(gprmax_available() is not None, reason="gprMax not installed")
#: a coarse radar (200 MHz: 1.8 cm cells) at 10 traces/s, enough to see the metal pipe, its
#: line in one chunk (one gprMax start)
COARSE = [
    "--frequency",
    "200",
    "--half-width",
    "0.6",
    "--trace-rate",
    "10",
    "--chunk",
    "64",
    "--window",
    "30",
]
#: the cheapest radargram (100 MHz, 2 traces/s), for what does not look at the traces
TINY = ["--frequency", "100", "--half-width", "0.5", "--trace-rate", "2"]


@pytest.fixture(scope="module")
def scheduler():
    """One Dask worker every radargram of the module runs on, through ``--scheduler``.

    One worker, so that the other test worker keeps its core; started once, not per command.
    """
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, dashboard_address=None, silence_logs=40
    ) as cluster:
        yield ["--workers", "1", "--scheduler", cluster.scheduler_address]


@pytest.fixture(scope="module")
def radar(tmp_path_factory, scheduler):
    """Fly gpr_terrain along its first line past the metal pipe; simulate its radargram.

    Outdoors in the scenario's breeze the LQI brings the antenna over the pipe (x = 2 m) at
    about t = 8 s: 9.5 s see its hyperbola's both flanks.
    """
    out = tmp_path_factory.mktemp("radar")
    assert slung(run_arguments("gpr_terrain", out, settings=["duration=9.5"], figures=True)) == 0
    command = ["survey", "radargram", str(out), "--out", str(out / "radar"), "--quiet"]
    assert slung([*command, *COARSE, *scheduler]) == 0
    return out


def test_the_radar_stamps_its_own_traces_at_its_rate(radar):
    numbers, stamps = read_trace_table(radar / "radar" / "LINE01.rad")
    seconds = np.array([(s - stamps[0]).total_seconds() for s in stamps])
    assert numbers.tolist() == list(range(1, len(numbers) + 1))
    assert np.diff(seconds) == pytest.approx(0.1, abs=1e-6)
    assert not (radar / "radar" / ".radargram").exists()  # the work is gone once complete


def test_georef_needs_no_truth_and_writes_accuracy_only_with_it(radar, tmp_path):
    out = tmp_path / "geo"
    assert slung(["survey", "georef", str(radar / "radar"), str(radar), "--out", str(out)]) == 0
    rows = np.genfromtxt(
        out / "LINE01.csv", delimiter=",", names=True, dtype=None, encoding="utf-8"
    )
    numbers, _ = read_trace_table(radar / "radar" / "LINE01.rad")
    assert rows["trace"].tolist() == numbers.tolist()  # the radar's own trace numbers
    assert (out / "accuracy.json").exists()
    # the heights above sea level: the ellipsoid's less the geoid's (50.3 m at the datum)
    separation = rows["height_m"] - rows["sea_level_height_m"]
    assert separation == pytest.approx(50.28, abs=0.05)


def test_gpr_software_opens_the_georeferenced_folder_with_its_own_readers(
    radar, tmp_path, readgssi
):
    """readgssi: the DZT with its DZG; ImpDAR: the RD3 with its COR; both at the csv's places."""
    from impdar.lib.load.load_ramac import load_ramac
    from readgssi.dzt import readdzt

    out = tmp_path / "geo"
    assert slung(["survey", "georef", str(radar / "radar"), str(radar), "--out", str(out)]) == 0
    rows = np.genfromtxt(
        out / "LINE01.csv", delimiter=",", names=True, dtype=None, encoding="utf-8"
    )
    header, channels, gps = readdzt(str(out / "LINE01.DZT"))
    assert channels[0].shape[1] == len(rows) == len(gps) and header["rhf_sps"] == 10
    assert gps["latitude"].to_numpy() == pytest.approx(rows["latitude_deg"], abs=1e-9)
    assert gps["longitude"].to_numpy() == pytest.approx(rows["longitude_deg"], abs=1e-9)
    ramac = load_ramac(str(out / "LINE01.rad"))
    assert ramac.tnum == len(rows)
    assert ramac.lat == pytest.approx(rows["latitude_deg"], abs=1e-9)
    assert ramac.elev == pytest.approx(rows["sea_level_height_m"], abs=1e-3)


def test_traces_outside_the_bag_or_a_table_not_the_files_are_refused(radar, tmp_path, capsys):
    late = ["--utc-start", "2026-06-01T11:00:00"]
    args = ["survey", "georef", str(radar / "radar"), str(radar), "--out", str(tmp_path), *late]
    assert slung(args) == 2
    assert "outside the bag's estimates" in capsys.readouterr().err
    broken = tmp_path / "broken"
    shutil.copytree(radar / "radar", broken)
    table = broken / "LINE01.traces.csv"
    table.write_text("\n".join(table.read_text().splitlines()[:-2]) + "\n")
    args = ["survey", "georef", str(broken), str(radar), "--out", str(tmp_path / "o")]
    assert slung(args) == 2
    assert "not this file's" in capsys.readouterr().err


def test_a_missing_gprmax_is_refused_and_a_failed_chunk_is_solved_on_the_rerun(
    radar, scheduler, tmp_path, capsys
):
    out = tmp_path / "again"
    args = ["survey", "radargram", str(radar), "--out", str(out), "--quiet", *TINY, *scheduler]
    assert slung([*args, "--gprmax", f"{sys.executable} -m no_such_gprmax"]) == 2
    assert "radar extra" in capsys.readouterr().err
    marker = tmp_path / "failed-once"
    flaky = tmp_path / "flaky_gprmax.sh"  # gprMax failing on its first model file, once
    flaky.write_text(
        f"if [ -e model.in ] && [ ! -e {marker} ]; then touch {marker}; echo boom; exit 3; fi"
        "\n"
        f'exec {sys.executable} -m gprMax "$@"\n'
    )
    flaky_args = [*args, "--chunk", "4", "--gprmax", f"sh {flaky}"]
    assert slung(flaky_args) == 1
    err = capsys.readouterr().err
    assert "gprMax failed on chunk" in err and "boom" in err and "again" in err
    assert not (out / "LINE01.rd3").exists()  # nothing half-written as if complete
    solved = sorted((out / ".radargram" / "LINE01").glob("chunk*.npz"))
    assert solved  # the other chunks are kept
    assert slung(flaky_args) == 0
    assert "1 chunks to solve" in capsys.readouterr().out
    clean = tmp_path / "clean"  # the same radargram without a failure: the same traces
    clean_args = ["survey", "radargram", str(radar), "--out", str(clean), "--quiet", *TINY]
    assert slung([*clean_args, *scheduler]) == 0
    assert (out / "LINE01.rd3").read_bytes() == (clean / "LINE01.rd3").read_bytes()


def test_the_report_places_the_buried_pipes_where_the_lines_cross_them(radar):
    pipes = json.loads((radar / "summary.json").read_text())["buried_pipes"]
    assert [p["x_m"] for p in pipes] == [2.0, 4.5]
    # line 0 runs from x = 0 east, line 1 from x = 6 west: a pipe along y at x crosses them
    # x and 6 − x along
    for pipe in pipes:
        crossings = pipe["crossings_along_m"]
        assert crossings["0"] == pytest.approx(pipe["x_m"], abs=1e-9)
        assert crossings["1"] == pytest.approx(6.0 - pipe["x_m"], abs=1e-9)
        assert pipe["crown_depth_m"] == pytest.approx(pipe["axis_depth_m"] - pipe["radius_m"])
    report = (radar / "report.md").read_text()
    assert "Buried pipes" in report and "pvc_water" in report
    assert (radar / "survey_map.png").stat().st_size > 10_000


def test_locate_finds_the_metal_pipe_where_it_lies(radar, tmp_path):
    """The metal pipe buried at x = 2 m (the scenario's), found from the radargram alone."""
    out = tmp_path / "locate"
    assert slung(["survey", "locate", str(radar / "radar"), str(radar), "--out", str(out)]) == 0
    found = json.loads((out / "locate.json").read_text())["pipes"]
    mine = [f for f in found if f["georeference"] == "payload" and f["pipe"] == 1]
    assert mine, found
    assert abs(mine[0]["x_m"] - 2.0) < 0.05  # a coarse 200 MHz model: 1.8 cm cells
    assert mine[0]["horizontal_error_m"] < 0.05
    assert abs(mine[0]["depth_error_m"]) < 0.05
    assert (out / "LINE01_radargram.png").stat().st_size > 10_000


def test_the_scene_draws_the_buried_pipes_under_the_ground(radar):
    """The bag's markers: a cylinder a pipe, its axis the scenario's depth below the ground."""
    from rosbags.highlevel import AnyReader
    from scipy.spatial.transform import Rotation

    from slung_model.terrain import Terrain

    ground = Terrain(slope=(0.1, 0.0), mounds=((3.0, 0.5, 0.3, 1.0),))  # gpr_terrain's
    scenario = {"pipe1": (2.0, 1.0, 0.4, 0.05), "pipe2": (4.5, 1.0, 1.0, 0.08)}  # x, y, depth, r
    drawn = {}
    with AnyReader([radar / "bag"]) as reader:
        topic = [c for c in reader.connections if c.topic == "/slung/scene/markers"]
        for c, _, raw in reader.messages(topic):
            for m in reader.deserialize(raw, c.msgtype).markers:
                if m.ns == "subsurface":
                    drawn.setdefault(m.text, []).append(m)
    assert sorted(drawn) == sorted(scenario) and all(len(v) == 1 for v in drawn.values())
    for name, (x, y, depth, radius) in scenario.items():
        m = drawn[name][0]
        assert m.type == 3  # CYLINDER
        top = ground.height_at(np.array([x]), np.array([y]))[0]
        p = m.pose.position
        assert (p.x, p.y, p.z) == pytest.approx((x, y, top - depth), abs=1e-9)
        assert (m.scale.x, m.scale.y) == pytest.approx((2 * radius, 2 * radius))
        q = m.pose.orientation
        axis = Rotation.from_quat([q.x, q.y, q.z, q.w]).apply([0.0, 0.0, 1.0])
        assert np.abs(axis) == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)  # heading 90°: along y
