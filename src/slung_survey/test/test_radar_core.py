"""The radar's ROS-free core against independent facts.

Facts checked: the geoid's separation against NGA's published EGM2008 test values; the
refracted travel time against a general minimizer of the same path and against Snell's law;
a radar file read back by ImpDAR's own RAMAC loader; a truncated or mismatched radar file
refused; a subsurface out of its model refused; and a small gprMax model's pipe echo, arriving
where the air-and-soil ray travel time puts it after the direct wave's time zero.
"""

from __future__ import annotations

import datetime

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from slung_model.parameters import ParameterRangeError
from slung_model.subsurface import subsurface_from_dict
from slung_model.terrain import terrain_from_parameters
from slung_survey.core.geoid import undulation
from slung_survey.core.locate import C0, LineTraces, envelope, reflection_time, refracted_time
from slung_survey.core.radar_files import (
    RadarFileError,
    RadarLine,
    read_trace_table,
    write_radar_line,
)
from slung_survey.core.radar_model import (
    RadarSettings,
    TracePlace,
    common_commands,
    input_file,
    layer_materials,
    model_grid,
    trace_commands,
)
from slung_survey.core.radar_run import gprmax_available, solve_chunk

# NGA's EGM2008 test points (output.dat of its 2.5' grid interpolator), tide-free
NGA_POINTS = [(37.0, 241.0, -26.151), (36.0, 242.983333, -29.171), (90.0, 0.0, 14.899)]


def test_the_geoid_separation_is_ngas_egm2008():
    lat, lon, n = np.array(NGA_POINTS).T
    assert undulation(lat, lon) == pytest.approx(n, abs=0.015)


def test_the_refracted_time_is_the_least_time_and_obeys_snell():
    n, ground = 2.5, 0.0
    s_a, z_a, s_p, z_p = 0.0, 0.5, 0.8, -0.6

    def path(u):
        return (np.hypot(u - s_a, z_a - ground) + n * np.hypot(s_p - u, ground - z_p)) / C0

    best = minimize_scalar(path, bounds=(s_a, s_p), method="bounded", options={"xatol": 1e-12})
    profile = (np.array([-5.0, 5.0]), np.array([ground, ground]))
    time = refracted_time(np.array([s_a]), np.array([z_a]), s_p, z_p, profile, n)[0]
    assert time == pytest.approx(best.fun, rel=1e-7)
    u = best.x  # Snell: sin θ_air = n sin θ_soil at the crossing
    sin_air = (u - s_a) / np.hypot(u - s_a, z_a)
    sin_soil = (s_p - u) / np.hypot(s_p - u, z_p)
    assert sin_air == pytest.approx(n * sin_soil, rel=1e-4)


def radar_line(traces=5, samples=64) -> RadarLine:
    rng = np.random.default_rng(0)
    start = datetime.datetime(2026, 6, 1, 12, 0, 1, 250000, tzinfo=datetime.timezone.utc)
    return RadarLine(
        data=rng.normal(size=(samples, traces)),
        dt=25e-12,
        trace=np.arange(1, traces + 1),
        utc=[start + datetime.timedelta(seconds=0.05 * i) for i in range(traces)],
        frequency=400e6,
        offset=0.1,
        trace_interval=0.05,
        by_distance=False,
        permittivity=7.0,
    )


def test_impdar_reads_the_radar_file_back(tmp_path):
    from impdar.lib.load.load_ramac import load_ramac

    line = radar_line()
    write_radar_line(line, tmp_path, "LINE01")
    data = load_ramac(str(tmp_path / "LINE01.rad"))
    assert (data.snum, data.tnum) == line.data.shape
    assert data.dt == pytest.approx(line.dt, rel=1e-6)
    scaled = data.data / np.abs(data.data).max()
    assert scaled == pytest.approx(line.data / np.abs(line.data).max(), abs=1e-4)
    numbers, stamps = read_trace_table(tmp_path / "LINE01.rad")
    assert numbers.tolist() == [1, 2, 3, 4, 5] and stamps == line.utc


def test_readgssi_reads_the_dzt_back(tmp_path):
    """GSSI's header as readgssi decodes it: sampling, rate, range, εr, antenna, date, scans."""
    from readgssi.dzt import readdzt

    line = radar_line()
    write_radar_line(line, tmp_path, "LINE01")
    header, channels, _ = readdzt(str(tmp_path / "LINE01.DZT"))
    samples, traces = line.data.shape
    assert header["rh_nsamp"] == samples + 2 and header["rh_nchan"] == 1
    assert header["rhf_sps"] == pytest.approx(20.0) and header["rhf_epsr"] == pytest.approx(7.0)
    assert header["rhf_range"] == pytest.approx((samples + 2) * 0.025, rel=1e-6)
    # readgssi's own μ0 and ε0 are rounded: its speed of light is 1.4e-4 off c
    assert header["samp_freq"] == pytest.approx(1 / line.dt, rel=5e-4)
    assert header["antfreq"][0] == 400 and header["rh_system"] == 0  # synthetic/gprMax
    assert header["rhb_cdt"] == line.utc[0].replace(second=0, microsecond=0)
    assert header["marks"] == []  # each scan's mark sample is 0
    scans = channels[0]
    assert scans.shape == (samples, traces)
    expected = line.data / np.abs(line.data).max()
    assert scans / np.abs(scans).max() == pytest.approx(expected, abs=1e-8)


def test_a_truncated_or_mismatched_radar_file_is_refused(tmp_path):
    write_radar_line(radar_line(), tmp_path, "LINE01")
    rd3 = tmp_path / "LINE01.rd3"
    rd3.write_bytes(rd3.read_bytes()[:-10])
    with pytest.raises(RadarFileError, match="truncated"):
        read_trace_table(tmp_path / "LINE01.rad")
    write_radar_line(radar_line(), tmp_path, "LINE01")
    dzt = tmp_path / "LINE01.DZT"
    dzt.write_bytes(dzt.read_bytes()[:-4])
    with pytest.raises(RadarFileError, match="truncated"):
        read_trace_table(tmp_path / "LINE01.rad")
    dzt.write_bytes(b"\x00" * 1024)
    with pytest.raises(RadarFileError, match="not a one-channel 32-bit DZT"):
        read_trace_table(tmp_path / "LINE01.rad")
    write_radar_line(radar_line(), tmp_path, "LINE01")
    table = tmp_path / "LINE01.traces.csv"
    table.write_text("\n".join(table.read_text().splitlines()[:-1]) + "\n")
    with pytest.raises(RadarFileError, match="declares 5"):
        read_trace_table(tmp_path / "LINE01.rad")


@pytest.mark.parametrize(
    "section, reason",
    [
        ({"pipes": [{"x": 0, "y": 0, "depth": 0.05, "radius": 0.1}]}, "through the ground"),
        ({"pipes": [{"x": 0, "y": 0, "depth": 1, "radius": 0.1, "material": "gold"}]}, "gold"),
        ({"layers": [{"permittivity": 0.5, "conductivity": 0}]}, "permittivity"),
        ({"pipes": [{"x": 0, "y": 0, "depth": 1, "radius": 0.1, "colour": 1}]}, "colour"),
    ],
)
def test_a_subsurface_out_of_its_model_is_refused(section, reason):
    with pytest.raises(ParameterRangeError, match=reason):
        subsurface_from_dict(section)


@pytest.mark.skipif(gprmax_available() is not None, reason="gprMax is not installed")
def test_a_gprmax_pipe_echo_arrives_at_the_ray_travel_time(tmp_path):
    """Seven traces over a metal pipe in flat soil, and the same without it (coarse, 200 MHz)."""
    settings = RadarSettings(frequency=200e6, half_width=0.7, air_above=0.15, depth_below=0.2)
    pipe = {"x": 0.0, "y": 0.0, "depth": 0.45, "radius": 0.05, "heading": 90.0}
    soil = [{"permittivity": 6.0, "conductivity": 0.001}]
    with_pipe = subsurface_from_dict({"layers": soil, "pipes": [pipe]})
    without = subsurface_from_dict({"layers": soil})
    terrain = terrain_from_parameters({})
    height = 0.4
    grid = model_grid(settings, with_pipe, height, 0.0)
    along = np.linspace(-0.3, 0.3, 7)
    places = [TracePlace(np.array([s, 0.0, height]), np.array([1.0, 0.0])) for s in along]
    common = common_commands(grid, settings, "test") + layer_materials(with_pipe)
    traces = {}
    for name, ground in (("pipe", with_pipe), ("soil", without)):
        scenes = [trace_commands(p, grid, settings, terrain, ground) for p in places]
        result = solve_chunk(str(tmp_path / name), 0, input_file(common, scenes), 7, 1)
        traces[name] = np.load(result.path)
    dt = float(traces["pipe"]["dt"])
    echo = envelope(traces["pipe"]["data"] - traces["soil"]["data"])
    direct = envelope(traces["soil"]["data"])
    t0 = np.argmax(direct[:, 3]) * dt - settings.offset / C0  # time zero: the direct wave
    picked = np.argmax(echo, axis=0) * dt
    line = LineTraces(echo, dt, along, np.full(7, height), np.zeros(7), settings.offset)
    axis = -pipe["depth"]
    expected = reflection_time(line, np.sqrt(6.0), t0, [0.0, axis, pipe["radius"]])
    # the FDTD echo's envelope peak and the ray's time agree to a fraction of the pulse (5 ns)
    assert np.abs(picked - expected).max() < 0.4e-9
    assert np.ptp(picked - expected) < 0.3e-9  # the hyperbola's shape, trace to trace


@pytest.mark.skipif(gprmax_available() is not None, reason="gprMax is not installed")
def test_merged_soil_boxes_are_the_same_model_as_a_box_a_column(tmp_path):
    """Two soil layers under a slope and a mound: ``soil_boxes``' merged runs, bit for bit.

    Against one box a column of the ground, written here, solved by gprMax the same way.
    """
    settings = RadarSettings(frequency=100e6, half_width=0.6, air_above=0.15, depth_below=0.2)
    layers = [
        {"thickness": 0.13, "permittivity": 4.0, "conductivity": 0.001},
        {"permittivity": 9.0, "conductivity": 0.01},
    ]
    ground = subsurface_from_dict({"layers": layers})
    terrain = terrain_from_parameters(
        {"ground_slope": [0.07, 0.0], "ground_mounds": [0.3, 0.0, 0.08, 0.2]}
    )
    grid = model_grid(settings, ground, 0.4, 0.2)
    place = TracePlace(np.array([0.0, 0.0, 0.45]), np.array([1.0, 0.0]))
    merged = trace_commands(place, grid, settings, terrain, ground)
    c = grid.cell
    s = -0.5 * grid.width + (np.arange(round(grid.width / c)) + 0.5) * c
    tops = terrain.height_at(s, np.zeros_like(s))
    base = tops.min() - grid.below_ground
    columns = []
    for i, top in enumerate(tops - base):
        middle = max(top - 0.13, 0.0)
        columns.append(
            f"#box: {i * c:.4f} {middle:.4f} 0 {(i + 1) * c:.4f} {top:.4f} {c:.4f} soil1"
        )
        columns.append(f"#box: {i * c:.4f} 0.0000 0 {(i + 1) * c:.4f} {middle:.4f} {c:.4f} soil2")
    per_column = columns + [m for m in merged if not m.startswith("#box")]
    assert sum(m.startswith("#box") for m in merged) < len(columns) / 4
    common = common_commands(grid, settings, "test") + layer_materials(ground)
    solved = [
        np.load(solve_chunk(str(tmp_path / name), 0, input_file(common, [scene]), 1, 1).path)
        for name, scene in (("merged", merged), ("columns", per_column))
    ]
    assert np.array_equal(solved[0]["data"], solved[1]["data"])
