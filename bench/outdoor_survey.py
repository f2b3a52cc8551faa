#!/usr/bin/env python3
"""Benchmark (not a test): planned surveys flown outdoors in a 4 m/s wind, three seeds.

Each seed is its own plan, plant and wind, none of which anything was tuned on: a survey over
gpr_terrain's ground planned with ``slung survey plan`` (7 lines 0.8 m apart at 1 m/s, antenna
0.4 m), on a cable of 1.2 / 1.0 / 1.4 m, lines at 20° / 0° / −30° from east, in a mean wind of
4 m/s from the south-west / west / south with Dryden gusts of σ 1 m/s, RTK fixed. Each is flown
(``slung run``, outdoor sensing, the EKF, mode lqi) and exported (``slung survey export``), and
the table gives what the survey is for, per seed and the median:

- the antenna's height above the ground (RMS error) and its cross-track distance from the
  lines (RMS), both over every state on a line (``summary.json``'s ``terrain_following`` and
  ``survey``), and the lines' coverage;
- the exported traces against the truth: horizontal RMS and the share of x-y NEES inside its
  95 % bound (``accuracy.json``);
- the largest swing, beside its floor: the swing that holding the payload at its flown velocity
  against the drag it met would take, atan(|F_h| / (m g − F_z)), with F the payload's drag
  reconstructed from the truth (m a_p − tension − m g);
- the real-time factor.

Usage: python bench/outdoor_survey.py [seeds, default 3]
"""

from __future__ import annotations

import json
import math
import pathlib
import statistics
import subprocess
import sys
import tempfile

import numpy as np

from slung_analysis.core.series import load_series
from slung_bringup.core.bagio import find_bag
from slung_cli.testing import slung_command

WIND_SPEED, GUST_SIGMA = 4.0, 1.0
#: per seed: cable [m], the lines' heading [deg from east], the wind's compass direction [deg]
CASES = ((1.2, 20.0, 225.0), (1.0, 0.0, 270.0), (1.4, -30.0, 180.0))
DATUM = "46.5197,6.5657,422.3"


def wind_from(compass_deg: float, speed: float) -> list[float]:
    """Return the ENU wind vector of a wind blowing *from* ``compass_deg`` (0 north, 90 east)."""
    heading = math.radians(compass_deg + 180.0)  # where it blows to
    return [round(speed * math.sin(heading), 3), round(speed * math.cos(heading), 3), 0.0]


def payload_drag(series) -> tuple[np.ndarray, np.ndarray]:
    """Return the payload's external force from the truth, averaged over 0.2 s, and its window.

    F = m a_p − T u − m g (u the unit vector from the payload to the drone, a_p from its
    velocity); the velocity's derivative is noisy at the states' rate, hence the average.
    """
    mass = float(series.plant_parameter("payload_mass"))
    acceleration = np.gradient(series.velocity[:, 3:6], series.t, axis=0)
    toward = series.drone - series.payload
    toward /= np.linalg.norm(toward, axis=1, keepdims=True)
    force = mass * acceleration - series.tension[:, None] * toward
    force[:, 2] += mass * 9.81
    window = max(1, int(round(0.2 / float(np.median(np.diff(series.t))))))
    kernel = np.ones(window) / window
    smooth = np.column_stack([np.convolve(force[:, i], kernel, "same") for i in range(3)])
    return smooth, window


def swing_floor(run: pathlib.Path) -> float:
    """Return the largest swing the payload's drag asked for [deg].

    Held against its drag (``payload_drag``) at the velocity it flew, the cable leans
    atan(|F_h| / (m g − F_z)) from the vertical.
    """
    series = load_series(find_bag(run))
    mass = float(series.plant_parameter("payload_mass"))
    smooth, window = payload_drag(series)
    lean = np.degrees(np.arctan2(np.hypot(smooth[:, 0], smooth[:, 1]), mass * 9.81 - smooth[:, 2]))
    return float(np.max(lean[window:-window]))


def fly(seed: int, folder: pathlib.Path) -> dict[str, float]:
    """Plan, fly and export one seed's survey; return its figures."""
    cable, heading, compass = CASES[seed % len(CASES)]
    plan = folder / f"survey_{seed}.yaml"
    subprocess.run(
        slung_command(
            "survey", "plan", "--rect", "0,0,6,5", "--spacing", "0.8", "--speed", "1",
            "--antenna-height", "0.4", "--heading", str(heading),
            "--set", f"cable_length={cable}", "--out", str(plan),
        ),
        check=True, capture_output=True,
    )  # fmt: skip
    run = folder / f"run_{seed}"
    wind = wind_from(compass, WIND_SPEED)
    subprocess.run(
        slung_command(
            "run", str(plan), "--no-figures", "--out", str(run), "--set", f"seed={seed}",
            "--set", f"plant.wind_mean={wind}", "--set",
            f"plant.wind_sigma_horizontal={GUST_SIGMA}",
        ),
        check=True, capture_output=True,
    )  # fmt: skip
    traces = run / "traces"
    subprocess.run(
        slung_command(
            "survey", "export", str(find_bag(run)), "--datum", DATUM, "--out", str(traces)
        ),
        check=True,
        capture_output=True,
    )
    summary = json.loads((run / "summary.json").read_text())
    accuracy = json.loads((traces / "accuracy.json").read_text())
    return {
        "lines": summary["survey"]["lines"],
        "antenna height RMS [cm]": 100
        * summary["terrain_following"]["antenna_height_rms_error_m"],
        "cross-track RMS [cm]": 100 * summary["survey"]["cross_track_rms_m"],
        "coverage [%]": summary["survey"]["coverage_pct"],
        "traces horizontal RMS [cm]": 100 * accuracy["horizontal_rms_m"],
        "traces NEES inside 95 % [%]": accuracy["xy_nees_inside_95_pct"],
        "largest swing [deg]": summary["max_swing_deg"],
        "swing floor [deg]": swing_floor(run),
        "real-time factor": summary["real_time_factor"],
    }


def main() -> None:
    """Fly every seed and print the table of the module docstring."""
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    with tempfile.TemporaryDirectory() as tmp:
        rows = {seed: fly(seed, pathlib.Path(tmp)) for seed in range(seeds)}
    names = list(next(iter(rows.values())))
    print("figure".ljust(30) + "".join(f"seed {s}".rjust(9) for s in rows) + "   median")
    for name in names:
        values = [rows[s][name] for s in rows]
        cells = "".join(f"{v:9.2f}" for v in values)
        print(f"{name:30s}{cells}{statistics.median(values):9.2f}")
    for seed in rows:
        cable, heading, compass = CASES[seed % len(CASES)]
        print(
            f"seed {seed}: cable {cable} m, lines at {heading:g} deg, wind "
            f"{WIND_SPEED:g} m/s from {compass:g} deg + gusts {GUST_SIGMA:g} m/s"
        )


if __name__ == "__main__":
    main()
