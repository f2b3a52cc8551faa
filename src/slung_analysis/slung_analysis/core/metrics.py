"""Step-response metrics of thesis §6.2 (2 % settling, overshoot, steady-state error), ROS-free."""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one axis' response to a step from ``initial`` to ``target`` at ``step_time``."""

    settling_time_s: float | None  # None: never stays inside the band
    overshoot_pct: float
    steady_state_error_m: float

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "settling_time_s": self.settling_time_s,
            "overshoot_pct": self.overshoot_pct,
            "steady_state_error_m": self.steady_state_error_m,
        }


def step_metrics(
    t: np.ndarray,
    y: np.ndarray,
    initial: float,
    target: float,
    step_time: float,
    band: float = 0.02,
    tail_s: float = 2.0,
) -> StepMetrics:
    """Return settling time, overshoot and steady-state error of one step response.

    Settling time: the last exit from ±band·|step| around ``target``; overshoot: % of the step
    beyond the target in the step's direction) and steady-state error (|mean of the last
    ``tail_s`` seconds − target|).
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    step = target - initial
    if step == 0.0:
        raise ValueError("a step response needs target != initial")
    after = t >= step_time
    ta, ya = t[after], y[after]
    if len(ta) == 0:
        raise ValueError("no samples after the step")
    outside = np.nonzero(np.abs(ya - target) > band * abs(step))[0]
    if len(outside) == 0:
        settling: float | None = 0.0
    elif outside[-1] == len(ya) - 1:
        settling = None
    else:
        settling = float(ta[outside[-1] + 1] - step_time)
    beyond = (ya - target) * math.copysign(1.0, step)
    overshoot = max(0.0, float(beyond.max())) / abs(step) * 100.0
    tail = t >= t[-1] - tail_s
    sse = abs(float(np.mean(y[tail])) - target)
    return StepMetrics(settling, overshoot, sse)


def attitude_sse(errors: np.ndarray, sample_rate: float, control_rate: float = 1000.0) -> float:
    """Return Σ e² of thesis eqs. 6.50-6.52 at the control rate, from ``sample_rate`` data."""
    errors = np.asarray(errors, dtype=float)
    return float(np.sum(errors**2) * control_rate / sample_rate)


def enu_z_to_thesis_z(z_enu: np.ndarray) -> np.ndarray:
    """Return z in the thesis's z-down convention: z_thesis = −z_enu (ours is ENU, z up)."""
    return -np.asarray(z_enu, dtype=float)


def hold_drift(t: np.ndarray, xy: np.ndarray, target, window_s: float = 10.0) -> float:
    """Return the largest horizontal distance of ``xy`` from ``target`` over the last window [m].

    The compare's drift figure: after the step the payload should hang still over its target,
    so what it wanders in the last ``window_s`` seconds (thesis §6.3's drift, for the payload).
    """
    t, xy = np.asarray(t, dtype=float), np.asarray(xy, dtype=float)
    hold = t >= t[-1] - window_s
    return float(np.max(np.hypot(*(xy[hold] - np.asarray(target, dtype=float)).T)))
