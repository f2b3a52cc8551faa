"""The thesis's published numbers our reports compare with, each with its section or table.

Kept apart from the code that computes our numbers, so that a reference value cannot drift into
a computation. docs/thesis-reference.md lists the same values for readers.
"""

from __future__ import annotations

#: Table 7.1 (simulation, payload response) and §6.2.3's maximum swing, for side-by-side reports.
TABLE_7_1 = {
    "io": {
        "x": {"settling_time_s": 7.51, "overshoot_pct": 2.0},
        "y": {"settling_time_s": 6.83, "overshoot_pct": 2.0},
        "steady_state_error_m": 0.0,
        "max_swing_deg": 7.2,
    },
    "fo": {
        "x": {"settling_time_s": 5.24, "overshoot_pct": 1.91},
        "y": {"settling_time_s": 7.80, "overshoot_pct": 2.20},
        "steady_state_error_m": 0.0,
        "max_swing_deg": 13.2,
    },
    "smc": {
        "x": {"settling_time_s": 5.43, "overshoot_pct": 1.95},
        "y": {"settling_time_s": 6.09, "overshoot_pct": 1.96},
        "steady_state_error_m": 0.0,
        "max_swing_deg": None,
    },
}

#: Table 4.1: measured LiDAR centroid error of the pendulum rig (thesis §4.3.1).
TABLE_4_1 = {
    "x": {"mean_m": 5.78e-4, "var_m2": 8.08e-5},
    "y": {"mean_m": 4.3e-8, "var_m2": 9.49e-6},
}

#: Hypothesis H1 (thesis §4.5): ±1σ bounds of the EKF error [m].
H1_BOUNDS_M = {"payload_rel": {"x": 0.020, "y": 0.017, "z": 0.005}, "drone": 0.008}

DIFFERENCES_NOTE = """Why our numbers differ from Table 7.1 (read before comparing):
- The trajectory is our reconstruction of fig. 6.8 (only a figure in the thesis): take-off is a
  0.2 m climb from hover at 1.1 m, and the 1 m x/y steps come at t = 5 s.
- The plant is re-derived (mass-matrix Lagrangian, quaternion attitude); the thesis's printed
  equations mix sign conventions, so its simulated plant is not exactly reproducible.
- Sensors are noisy and delayed here (mocap σ 1 mm at 100 Hz with 10 ms delay, IMU noise); the
  thesis's tuning simulation had no sensor model.
- The D terms act on the measurement and the integrators only run within `integral_band` of the
  setpoint (anti-windup); with the literal laws (`controller.derivative_on=error`,
  `controller.integral_band=0`) the tiny Ki of Table 6.1 leaves a ~1 cm offset decaying over
  minutes."""
