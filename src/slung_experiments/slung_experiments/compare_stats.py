"""The comparison's statistics: headline figures, medians and spreads over seeds, verdicts."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

CONDITIONS = ("nominal", "delay_10ms", "gust")
HOLD_WINDOW_S = 10.0  # drift is measured over the last 10 s (the hold after the step)


#: The per-run figures ``compare.md`` aggregates over seeds (all: lower is better).
HEADLINE = (
    "cost",
    "settling_x_s",
    "settling_y_s",
    "overshoot_x_pct",
    "overshoot_y_pct",
    "max_swing_deg",
    "attitude_sse",
    "payload_drift_m",
)


def headline(metrics: dict[str, Any]) -> dict[str, float | None]:
    """Return the ``HEADLINE`` figures of one flight (settling None: never in the 2 % band)."""
    return {
        "cost": metrics["cost"],
        "settling_x_s": metrics["x"]["settling_time_s"],
        "settling_y_s": metrics["y"]["settling_time_s"],
        "overshoot_x_pct": metrics["x"]["overshoot_pct"],
        "overshoot_y_pct": metrics["y"]["overshoot_pct"],
        "max_swing_deg": metrics["max_swing_deg"],
        "attitude_sse": float(sum(metrics["attitude_sse"])),
        "payload_drift_m": metrics["payload_drift_m"],
    }


def spread(values: list[float | None]) -> dict[str, float | None]:
    """Median, min and max over seeds; a never-settled run (None) counts as the worst."""
    finite = [math.inf if v is None else float(v) for v in values]
    stats = {
        "median": float(np.median(finite)),
        "min": min(finite),
        "max": max(finite),
        "n": len(finite),
    }
    return {k: (None if isinstance(v, float) and math.isinf(v) else v) for k, v in stats.items()}


def aggregate(runs: list[dict[str, Any]], modes) -> dict[str, Any]:
    """Per controller and condition, the ``spread`` of every ``HEADLINE`` figure over seeds.

    A controller's conditions are those its runs were flown under; a figure none of its flights
    has (the graph rows have no objective) is left out; a failed flight counts as the worst.
    """
    table: dict[str, Any] = {}
    for mode in modes:
        own = [r["conditions"] for r in runs if r["controller"] == mode]
        table[mode] = {
            condition: {
                key: spread([f[condition].get(key) for f in own])
                for key in HEADLINE
                if any(key in f[condition] for f in own)
            }
            for condition in own[0]
        }
    return table


def better_beyond_spread(a: list[float | None], b: list[float | None]) -> str:
    """Return ``"a"`` if every seed of a beats every seed of b, ``"b"`` if reversed, or overlap."""
    worst = [math.inf if v is None else v for v in a], [math.inf if v is None else v for v in b]
    if max(worst[0]) < min(worst[1]):
        return "a"
    if max(worst[1]) < min(worst[0]):
        return "b"
    return "overlap"


def fo_versus_io(runs: list[dict[str, Any]]) -> dict[str, dict[str, str]]:
    """Per condition and figure: ``"FO"``, ``"IO"`` (better on every seed) or ``"overlap"``."""
    labels = {"a": "FO", "b": "IO", "overlap": "overlap"}
    verdict = {}
    for condition in CONDITIONS:
        values = {
            m: [r["conditions"][condition] for r in runs if r["controller"] == m]
            for m in ("fo", "io")
        }
        verdict[condition] = {
            key: labels[
                better_beyond_spread(
                    [v[key] for v in values["fo"]], [v[key] for v in values["io"]]
                )
            ]
            for key in HEADLINE
        }
    return verdict
