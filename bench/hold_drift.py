#!/usr/bin/env python3
"""Benchmark (not a test): the payload LQI's hold drift against the EKF that feeds it.

Flies ``payload_step`` (mode lqi, 20 s of sim, seed 0) through the graph with three filters:
the default (the thesis's R and W), ``ekf.preset=outdoor``, and the white filter ``slung
tune-ekf`` fits on a nominal run (W 5.3e-5 × the thesis's, R 8.1e-5 / 4.1e-6 m²,
docs/estimation.md), nominal and in the compare's gusts. Per run: the payload's hold drift (the
compare's figure: its largest distance from (1, 1) over the last 10 s), the EKF's payload − drone
x RMS and the share of NEES inside its 95 % bound. The compare's truth row (the LQI fed the
payload's true offset) holds 0.116 cm on seed 0 (docs/compare/compare.json).

Usage: python bench/hold_drift.py   (from the repository root; `make build` first)
"""

from __future__ import annotations

import json
import pathlib
import subprocess
import tempfile

from slung_analysis.core.metrics import hold_drift
from slung_analysis.core.series import load_series
from slung_experiments.compare import GUST
from slung_experiments.compare_graph import wind_settings

ROOT = pathlib.Path(__file__).resolve().parents[1]
THESIS_W = (4.9e-3, 4.9e-3, 4.9e-3, 1.44e-2, 1.44e-2)
FITTED_WHITE = [
    f"ekf.input_noise=[{','.join(f'{5.3e-5 * w:.4g}' for w in THESIS_W)}]",
    "ekf.payload_noise=[8.1e-5,4.1e-6]",
]
FILTERS = {"default": [], "outdoor": ["ekf.preset=outdoor"], "fitted white": FITTED_WHITE}
ROWS = [(f, "nominal") for f in FILTERS] + [("default", "gust"), ("fitted white", "gust")]


def fly(sets: list[str], out: pathlib.Path) -> dict:
    """Run payload_step with ``sets``; return its drift [cm], x RMS [cm] and NEES share [%]."""
    args = [str(ROOT / "slung"), "run", "payload_step", "--out", str(out), "--force"]
    for s in ["duration=20", *sets]:
        args += ["--set", s]
    subprocess.run([*args, "--no-animation"], check=True, capture_output=True)
    series = load_series(out / "bag")
    estimation = json.loads((out / "summary.json").read_text())["estimation"]
    return {
        "drift": 100 * hold_drift(series.t, series.payload[:, :2], (1.0, 1.0)),
        "rms": 100 * estimation["payload_rel_rms_m"]["x"],
        "nees": estimation["nees_in_95_pct"],
    }


def main() -> int:
    """Fly every row; print the table."""
    print("| filter | condition | hold drift [cm] | payload x RMS [cm] | NEES inside 95 % |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, condition in ROWS:
            sets = FILTERS[name] + (wind_settings(GUST) if condition == "gust" else [])
            r = fly(sets, pathlib.Path(tmp) / "run")
            cells = f"{r['drift']:.2f} | {r['rms']:.2f} | {r['nees']:.1f} %"
            print(f"| {name} | {condition} | {cells} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
