"""Step-response metrics of thesis §6.2 (settling in a 2 % band, overshoot, steady-state error). ROS-free."""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

#: Table 7.1 (simulation, payload response) and §6.2.3's maximum swing, for side-by-side reports.
TABLE_7_1 = {
    "io": {"x": {"settling_time_s": 7.51, "overshoot_pct": 2.0}, "y": {"settling_time_s": 6.83, "overshoot_pct": 2.0},
           "steady_state_error_m": 0.0, "max_swing_deg": 7.2},
    "fo": {"x": {"settling_time_s": 5.24, "overshoot_pct": 1.91}, "y": {"settling_time_s": 7.80, "overshoot_pct": 2.20},
           "steady_state_error_m": 0.0, "max_swing_deg": 13.2},
    "smc": {"x": {"settling_time_s": 5.43, "overshoot_pct": 1.95}, "y": {"settling_time_s": 6.09, "overshoot_pct": 1.96},
            "steady_state_error_m": 0.0, "max_swing_deg": None},
}


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one axis' response to a step from ``initial`` to ``target`` at ``step_time``."""

    settling_time_s: float | None   # None: never stays inside the band
    overshoot_pct: float
    steady_state_error_m: float

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"settling_time_s": self.settling_time_s, "overshoot_pct": self.overshoot_pct,
                "steady_state_error_m": self.steady_state_error_m}


def step_metrics(t: np.ndarray, y: np.ndarray, initial: float, target: float, step_time: float,
                 band: float = 0.02, tail_s: float = 2.0) -> StepMetrics:
    """Settling time (last exit from ±band·|step| around ``target``), overshoot (% of the step,
    beyond the target in the step's direction) and steady-state error (|mean of the last
    ``tail_s`` seconds − target|)."""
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
    """Σ e² of thesis eqs. 6.50-6.52 over control-rate samples, estimated from ``sample_rate`` data."""
    errors = np.asarray(errors, dtype=float)
    return float(np.sum(errors ** 2) * control_rate / sample_rate)


def enu_z_to_thesis_z(z_enu: np.ndarray) -> np.ndarray:
    """The thesis plots z positive down (its inertial frame); ours is ENU, z up: z_thesis = −z_enu."""
    return -np.asarray(z_enu, dtype=float)
