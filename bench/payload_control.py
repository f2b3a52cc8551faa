"""The payload LQI against its targets: 3 seeds through the node graph with the real EKF.

Flies ``payload_step`` (mode lqi) and ``thesis_step`` with IO's tuned gains and a ZVD shaper
(``docs/compare/gains-io.yaml``) through ``slung run`` under four conditions, seeds 0-2:

- nominal;
- gust: ``slung compare``'s Dryden gusts (σ 1 / 0.5 m/s, L 5 m, V 2 m/s, drag 0.3 / 0.2 N s/m);
- blackout: no LiDAR return from 5.5 to 7.5 s (the payload's move);
- delay_10ms: the motion capture's delay 20 ms instead of 10 (the graph has no IMU delay; the
  core loop of ``slung compare`` delays both), the lqi's ``pose_wait`` 30 ms;

plus SMC's tuned gains in the gust (the reference of the drift target) and mode lqi fed the
payload's truth through the ROS-free closed loop (nominal and gust), the reference of "within
10 % of the truth". Each figure is the median of the 3 seeds. A run already done in the work
directory is not flown again.

    python bench/payload_control.py --out docs/payload-control [--work /tmp/payload-control]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import statistics
import subprocess
import sys

import numpy as np

from slung_bringup.compare import GUST, HOLD_WINDOW_S
from slung_bringup.core.bagio import read_bag
from slung_bringup.core.metrics import step_metrics
from slung_bringup.core.scenario import load_scenario
from slung_bringup.tune import read_gains_yaml, tuning_problem

ROOT = pathlib.Path(__file__).resolve().parents[1]
SEEDS = (0, 1, 2)
GUST_SETTINGS = [
    f"plant.wind_sigma_horizontal={GUST.sigma_horizontal}",
    f"plant.wind_sigma_vertical={GUST.sigma_vertical}",
    f"plant.wind_length_scale={GUST.length_scale}",
    f"plant.wind_airspeed={GUST.airspeed}",
    f"plant.wind_drone_drag={GUST.drone_drag}",
    f"plant.wind_payload_drag={GUST.payload_drag}",
]
CONDITIONS = {
    "nominal": [],
    "gust": GUST_SETTINGS,
    "blackout": ["vlp16.blackout=[5.5,7.5]"],
    # the lqi's drone filter takes a pose pose_wait after its stamp, which must exceed the delay
    "delay_10ms": ["plant.mocap_delay=0.02", "controller.pose_wait=0.03"],
}
TARGET = (1.0, 1.0)  # thesis_step's payload target in x, y [m]
STEP = 5.0
MAX_SWING_DEG = 2.5


def tuned(mode: str) -> list[str]:
    """``--set`` of the tuned gains ``slung compare`` left in docs/compare."""
    _, gains = read_gains_yaml(ROOT / "docs" / "compare" / f"gains-{mode}.yaml")
    return [f"controller.mode={mode}"] + [f"controller.{k}={v!r}" for k, v in gains.items()]


ROWS = {
    "lqi": ("payload_step", []),
    "io+zvd": ("thesis_step", tuned("io") + ["trajectory.shaper=zvd"]),
    "smc": ("thesis_step", tuned("smc")),
}
FLOWN = {"lqi": tuple(CONDITIONS), "io+zvd": tuple(CONDITIONS), "smc": ("gust",)}


def fly(row: str, condition: str, seed: int, work: pathlib.Path) -> dict:
    """Run one flight (or read the one done); return its figures."""
    out = work / f"{row}-{condition}-seed{seed}"
    if not (out / "summary.json").exists():
        scenario, sets = ROWS[row]
        args = [str(ROOT / "slung"), "run", scenario, "--out", str(out), "--set", f"seed={seed}"]
        for s in sets + CONDITIONS[condition]:
            args += ["--set", s]
        print(f"{row} {condition} seed {seed}", flush=True)
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    summary = json.loads((out / "summary.json").read_text())
    return figures_of_bag(out / "bag", summary)


def figures_of_bag(bag: pathlib.Path, summary: dict) -> dict:
    """Swing, settling, the payload's drift over the last 10 s, failsafe steps of one run."""
    t, payload = [], []
    for m in read_bag(bag, ["/slung/state"]):
        p = m.msg.payload_position
        t.append(m.msg.header.stamp.sec + m.msg.header.stamp.nanosec * 1e-9)
        payload.append((p.x, p.y))
    t, payload = np.array(t), np.array(payload)
    failsafe = sum(
        1
        for m in read_bag(bag, ["/slung/controller/status"])
        if m.msg.failsafe and m.msg.header.stamp.sec + m.msg.header.stamp.nanosec * 1e-9 > 0.1
    )
    return {
        "max_swing_deg": summary["max_swing_deg"],
        "settling_x_s": summary["payload"]["x"]["settling_time_s"],
        "settling_y_s": summary["payload"]["y"]["settling_time_s"],
        "drift_m": drift(t, payload),
        "failsafe_status_msgs": failsafe,
        "status": summary.get("status"),
    }


def drift(t: np.ndarray, payload: np.ndarray) -> float:
    """Return the payload's largest horizontal distance from its target over the last 10 s."""
    hold = t >= t[-1] - HOLD_WINDOW_S
    return float(np.max(np.hypot(*(payload[hold] - np.array(TARGET)).T)))


def truth_figures(condition: str, seed: int) -> dict:
    """Mode lqi fed the payload's truth in the ROS-free closed loop (``payload_step``)."""
    sets = [f"seed={seed}"] + CONDITIONS[condition]
    problem = tuning_problem(load_scenario("payload_step", sets), "lqi")
    record, _ = problem.simulate(record_every=10)
    a = record.arrays()
    t, payload = a["time"], a["payload"]
    settle = [step_metrics(t, payload[:, i], 0.0, TARGET[i], STEP).settling_time_s for i in (0, 1)]
    return {
        "max_swing_deg": float(np.degrees(np.max(a["swing"]))),
        "settling_x_s": settle[0],
        "settling_y_s": settle[1],
        "drift_m": drift(t, payload[:, :2]),
    }


def median(values) -> float | None:
    """Median of the seeds (None: a seed never settled)."""
    return None if any(v is None for v in values) else float(statistics.median(values))


def bound(max_swing_deg: float) -> tuple[float, float]:
    """Return the rest-to-rest bound over the 1.41 m diagonal and the 2 % band-entry bound [s]."""
    a = 9.81 * math.tan(math.radians(max_swing_deg))
    rest = 2.0 * math.sqrt(math.sqrt(2.0) / a)
    far, near = math.sqrt(2.0) * 1.02, math.sqrt(2.0) * 0.98
    return rest, 2.0 * math.sqrt(far / a) - math.sqrt(2.0 * (far - near) / a)


def main(argv=None) -> int:
    """Fly everything, write results.json and results.md into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "payload-control")
    parser.add_argument("--work", type=pathlib.Path, default=pathlib.Path("/tmp/payload-control"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    runs = {
        (row, condition): [fly(row, condition, seed, args.work) for seed in SEEDS]
        for row, conditions in FLOWN.items()
        for condition in conditions
    }
    runs.update(
        {
            ("lqi (truth)", c): [truth_figures(c, seed) for seed in SEEDS]
            for c in ("nominal", "gust")
        }
    )
    table = {
        f"{row}/{condition}": {
            key: median([r[key] for r in seeds]) for key in seeds[0] if key != "status"
        }
        for (row, condition), seeds in runs.items()
    }
    results = {
        "seeds": list(SEEDS),
        "medians": table,
        "per_seed": {f"{r}/{c}": v for (r, c), v in runs.items()},
        "bound_s": dict(zip(("rest_to_rest", "band_entry"), bound(MAX_SWING_DEG))),
    }
    (args.out / "results.json").write_text(json.dumps(results, indent=2))
    (args.out / "results.md").write_text(markdown(results))
    print((args.out / "results.md").read_text())
    return 0


def markdown(results: dict) -> str:
    """Return the results table as Markdown."""

    def cell(v, digits=2):
        return "never" if v is None else f"{v:.{digits}f}"

    lines = [
        "| row / condition | max swing [deg] | settling x [s] | settling y [s] | "
        "drift last 10 s [cm] | failsafe msgs |",
        "|---|---|---|---|---|---|",
    ]
    for name, m in results["medians"].items():
        lines.append(
            f"| {name} | {cell(m['max_swing_deg'])} | {cell(m['settling_x_s'])} | "
            f"{cell(m['settling_y_s'])} | {cell(100 * m['drift_m'], 1)} | "
            f"{cell(m.get('failsafe_status_msgs'), 0) if 'failsafe_status_msgs' in m else '-'} |"
        )
    rest, band = results["bound_s"]["rest_to_rest"], results["bound_s"]["band_entry"]
    lines += [
        "",
        f"Medians of seeds {results['seeds']}. The physical bound at {MAX_SWING_DEG}°: "
        f"{rest:.2f} s rest to rest over the 1.41 m diagonal, {band:.2f} s to enter the 2 % "
        "band for good.",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
