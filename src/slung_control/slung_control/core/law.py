"""What every control law shares: its configuration, one step's output, saturation helpers.

The cascade (``controller``) and the sliding-mode controller (``smc``) both import this module
and nothing of each other. Values are floats (one controller) or arrays with a trailing batch
axis (the tuner).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np

from slung_model.parameters import default

from .fractional import OperatorSpec
from .gains import IO_GAINS, GainSet, LqiGainSet, SmcGainSet

#: The gain set each mode flies.
GAIN_TYPES = {"io": GainSet, "fo": GainSet, "smc": SmcGainSet, "lqi": LqiGainSet}

MODES = ("io", "fo", "smc", "lqi")


@dataclass(frozen=True)
class ControllerConfig:
    """Everything that defines the controller apart from its state."""

    mode: str = "io"
    gains: GainSet = IO_GAINS
    operator: OperatorSpec = field(default_factory=OperatorSpec)
    total_mass: float = default("drone_mass") + default("payload_mass")  # M + m [kg], feed-forward
    gravity: float = default("gravity")
    hover_feedforward: bool = True  # add (M+m)g to the thrust command
    l_roll: float = default("l_roll")  # [m], eq. 6.18
    l_pitch: float = default("l_pitch")  # [m], eq. 6.19
    force_limit_xy: float = 10.0  # |F_x|, |F_y| limit [N]
    thrust_max: float = 4 * default("kf")  # 4 Kf [N]
    torque_limit: float = 1.0  # |τ| limit per axis [N m]
    derivative_on: str = "measurement"  # or "error"
    #: position D orders 0 < ζ < 1 as s · s^(ζ−1): no D output for a constant position
    #: (``OperatorSpec.dc_zero``); False: the thesis's literal split s^0 · s^ζ
    derivative_dc_zero: bool = True
    integral_band: float = (
        0.05  # x, y integrate only while |e| < band [m]; 0 = always (literal thesis)
    )
    inertia: tuple[float, float, float] = (
        default("inertia_x"),
        default("inertia_y"),
        default("inertia_z"),
    )  # Ix, Iy, Iz [kg m²] (SMC's model)
    max_tilt: float = 0.35  # attitude reference limit of the SMC [rad]
    # mode lqi: the model's payload, cable and damping, and how it uses the estimate
    payload_mass: float = default("payload_mass")  # m [kg]
    cable_length: float = default("cable_length")  # L [m]
    damping: float = default("damping")  # b [N s/m]
    max_swing: float = math.radians(2.2)  # the planned moves' cable angle limit [rad]
    ramp_time: float = 0.5  # s, how long the planned payload acceleration takes to change
    estimate_delay: float = 0.1  # d [s]: a step at t uses the estimate stamped <= t - d
    estimate_timeout: float = 0.3  # s without an accepted payload update: drone-only control
    handover_time: float = 0.5  # s for the payload feedback's share to go 0 <-> 1
    # rad/s: the EKF's external forces are filtered at this bandwidth for the reference that
    # holds the payload still under them (``disturbance``); 0: their static equilibrium only
    disturbance_bandwidth: float = 0.0
    velocity_bandwidth: float = 15.0  # rad/s, the drone state filter (mocap + accelerometer)
    pose_wait: float = 0.02  # s after its stamp a pose enters that filter (> the mocap's delay)
    pose_timeout: float = 0.1  # s: an older pose (or none) makes a step fail safe

    def flies(self, stamp_ns: int, pose_stamp_ns: int | None) -> bool:
        """Say whether the step at ``stamp_ns`` flies the law on a pose stamped ``pose_stamp_ns``.

        The loop's rule, the controller node's and the tuner's closed loop's alike: a pose (the
        newest received, None before the first) older than ``pose_timeout`` makes the step
        fail safe: level attitude, hover thrust.
        """
        return pose_stamp_ns is not None and stamp_ns - pose_stamp_ns <= self.pose_timeout * 1e9

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first inconsistent setting."""
        if self.mode not in MODES:
            raise ValueError(f"parameter 'mode' must be one of {MODES}, got '{self.mode}'")
        if self.derivative_on not in ("measurement", "error"):
            raise ValueError(
                "parameter 'derivative_on' must be 'measurement' or 'error', got "
                f"'{self.derivative_on}'"
            )
        for name in (
            "total_mass",
            "gravity",
            "l_roll",
            "l_pitch",
            "force_limit_xy",
            "thrust_max",
            "torque_limit",
            "max_tilt",
            "payload_mass",
            "cable_length",
            "max_swing",
            "ramp_time",
            "estimate_timeout",
            "handover_time",
            "velocity_bandwidth",
            "pose_wait",
            "pose_timeout",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"parameter '{name}' must be a finite number > 0, got {value}")
        if not all(math.isfinite(i) and i > 0.0 for i in self.inertia):
            raise ValueError(
                f"parameters 'inertia_x/y/z' must be finite numbers > 0, got {self.inertia}"
            )
        if not isinstance(self.gains, GAIN_TYPES[self.mode]):
            raise ValueError(f"mode '{self.mode}' needs {GAIN_TYPES[self.mode].__name__} gains")
        if not (math.isfinite(self.disturbance_bandwidth) and self.disturbance_bandwidth >= 0.0):
            raise ValueError(
                "parameter 'disturbance_bandwidth' must be a finite number >= 0, got "
                f"{self.disturbance_bandwidth}"
            )
        if not (math.isfinite(self.estimate_delay) and self.estimate_delay >= 0.0):
            raise ValueError(f"parameter 'estimate_delay' must be >= 0, got {self.estimate_delay}")
        if self.payload_mass >= self.total_mass:
            raise ValueError("parameter 'payload_mass' must be below drone_mass + payload_mass")
        if self.mode == "io":
            for axis in ("x", "y", "z", "roll", "pitch", "yaw"):
                g = getattr(self.gains, axis)
                if np.any(np.asarray(g.zeta) != 1.0) or np.any(
                    np.asarray(getattr(g, "xi", 1.0)) != 1.0
                ):
                    raise ValueError(f"parameter '{axis}_zeta'/'{axis}_xi' must be 1 in mode 'io'")

    @property
    def hover_thrust(self) -> float:
        """(M+m) g [N]."""
        return self.total_mass * self.gravity


@dataclass
class ControllerOutput:
    """One control step: commands and the internals the status message reports."""

    thrust: Any
    torque: tuple[Any, Any, Any]
    force: tuple[Any, Any, Any]
    position_error: tuple[Any, Any, Any]
    attitude_error: tuple[Any, Any, Any]
    p_term: tuple[Any, Any, Any]
    i_term: tuple[Any, Any, Any]
    d_term: tuple[Any, Any, Any]
    saturated: Any
    anti_windup: Any
    failsafe: bool = False
    payload_weight: float = 0.0  # mode lqi: the payload feedback's share, 0..1
    estimate_age: float = 0.0  # mode lqi: the command's time less the estimate's stamp [s]

    @classmethod
    def level_hover(cls, hover_thrust, torque, attitude_error, zero) -> ControllerOutput:
        """Return the failsafe command: hover thrust, the levelling torques, no position terms."""
        zeros = (zero, zero, zero)
        return cls(
            hover_thrust + zero,
            torque,
            zeros,
            zeros,
            attitude_error,
            zeros,
            zeros,
            zeros,
            False,
            False,
            failsafe=True,
        )

    @property
    def wrench(self) -> np.ndarray:
        """[F, τx, τy, τz] for the mixer (shape (4,) or (4, N))."""
        return np.array([self.thrust, *self.torque])


def clip(x, low, high):
    """``x`` limited to [low, high]; floats or arrays.

    Compiles with numba too (``slung_tuning.batch_loop``: the SMC law), which resolves the
    float branch.
    """
    if isinstance(x, float):
        return min(max(x, low), high)
    return np.minimum(np.maximum(x, low), high)


def any_of(flags: list) -> Any:
    """Element-wise OR of flags that are bools or arrays (a batch)."""
    if any(isinstance(f, np.ndarray) for f in flags):
        return np.logical_or.reduce([np.asarray(f) for f in flags])
    return any(bool(f) for f in flags)
