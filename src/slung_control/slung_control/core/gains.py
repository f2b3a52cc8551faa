"""Controller gains (thesis Table 6.1, our SMC) and their flat parameter names, ROS-free.

Every gain set is a frozen dataclass of per-axis dataclasses (plus optional scalar fields); its
flat names ``<axis>_<gain>`` are the controller node's parameter names, the tuner's variables and
the keys of a gains YAML. Gains may be floats (one controller) or arrays (one value per batch
column, the tuner).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, is_dataclass, replace
import math
from typing import Any, TypeVar

T = TypeVar("T")


def to_flat(gains: Any) -> dict[str, Any]:
    """``{"x_kp": ..., "roll_zeta": ..., "position_boundary": ...}`` of a gain set."""
    out = {}
    for f in fields(gains):
        value = getattr(gains, f.name)
        if is_dataclass(value):
            for key, v in asdict(value).items():
                out[f"{f.name}_{key}"] = v if hasattr(v, "shape") else float(v)
        else:
            out[f.name] = value if hasattr(value, "shape") else float(value)
    return out


def from_flat(base: T, flat: dict[str, Any]) -> T:
    """Return ``base`` with each entry present in ``flat`` replaced (arrays kept as arrays)."""

    def value(v):
        return v if hasattr(v, "shape") else float(v)

    updated = {}
    for f in fields(base):
        current = getattr(base, f.name)
        if is_dataclass(current):
            changes = {
                g.name: value(flat[f"{f.name}_{g.name}"])
                for g in fields(current)
                if f"{f.name}_{g.name}" in flat
            }
            updated[f.name] = replace(current, **changes)
        elif f.name in flat:
            updated[f.name] = value(flat[f.name])
    return replace(base, **updated)


POSITION_AXES = ("x", "y", "z")
ATTITUDE_AXES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class PositionGains:
    """C(s) = Kp + Ki s^−ξ + Kd s^ζ (thesis eqs. 6.11-6.16); IO is ξ = ζ = 1."""

    kp: float
    ki: float
    kd: float
    xi: float = 1.0
    zeta: float = 1.0


@dataclass(frozen=True)
class AttitudeGains:
    """C(s) = Kp + Kd s^ζ (thesis eqs. 6.27-6.32); IO is ζ = 1."""

    kp: float
    kd: float
    zeta: float = 1.0


@dataclass(frozen=True)
class GainSet:
    """Gains of the three position PIDs and the three attitude PDs."""

    x: PositionGains
    y: PositionGains
    z: PositionGains
    roll: AttitudeGains
    pitch: AttitudeGains
    yaw: AttitudeGains

    def to_flat(self) -> dict[str, float]:
        """``{"x_kp": ..., "roll_zeta": ...}``: the controller node's parameter names."""
        return to_flat(self)

    @classmethod
    def from_flat(cls, flat: dict[str, float], base: "GainSet") -> "GainSet":
        """Return ``base`` with every ``<axis>_<gain>`` entry of ``flat`` replacing its value."""
        return from_flat(base, flat)

    def tunable_names(self, mode: str) -> list[str]:
        """Flat names PSO tunes: 15 for IO (orders fixed at 1), 24 for FO (thesis §6.2.2)."""
        names = []
        for axis in POSITION_AXES:
            names += [f"{axis}_kp", f"{axis}_ki", f"{axis}_kd"] + (
                [f"{axis}_xi", f"{axis}_zeta"] if mode == "fo" else []
            )
        for axis in ATTITUDE_AXES:
            names += [f"{axis}_kp", f"{axis}_kd"] + ([f"{axis}_zeta"] if mode == "fo" else [])
        return names


#: Table 6.1, PSO-tuned integer-order gains.
IO_GAINS = GainSet(
    x=PositionGains(1.1304, 0.0015, 2.7938),
    y=PositionGains(1.8656, 0.0085, 3.9026),
    z=PositionGains(49.7706, 5.8050, 14.8683),
    roll=AttitudeGains(1.9775, 0.4359),
    pitch=AttitudeGains(1.9931, 0.2759),
    yaw=AttitudeGains(0.6598, 0.2866),
)

#: Table 6.1, PSO-tuned fractional-order gains.
FO_GAINS = GainSet(
    x=PositionGains(1.9620, 0.0113, 3.7783, 0.3326, 1.0108),
    y=PositionGains(2.3385, 0.0072, 4.1551, 1.2246, 1.0212),
    z=PositionGains(48.4369, 26.3941, 48.4726, 0.9115, 0.5715),
    roll=AttitudeGains(1.5186, 0.4170, 0.9867),
    pitch=AttitudeGains(1.8250, 0.2152, 1.4381),
    yaw=AttitudeGains(0.8969, 0.0978, 0.9004),
)

TABLE_6_1 = {"io": IO_GAINS, "fo": FO_GAINS}


@dataclass(frozen=True)
class SlidingAxisGains:
    """One sliding surface s = ė + λ e, reaching law ṡ = −η s − k sat(s/φ) (see ``smc``)."""

    lam: float  # λ, slope of the surface [1/s]
    eta: float  # η, proportional reaching rate [1/s]
    k: float  # switching gain [m/s² or rad/s²]


@dataclass(frozen=True)
class SmcGainSet:
    """Gains of the sliding-mode controller: six surfaces and two boundary-layer widths."""

    x: SlidingAxisGains
    y: SlidingAxisGains
    z: SlidingAxisGains
    roll: SlidingAxisGains
    pitch: SlidingAxisGains
    yaw: SlidingAxisGains
    position_boundary: float = 0.3  # φ of the position surfaces [m/s]; 0 = sign law
    attitude_boundary: float = 0.5  # φ of the attitude surfaces [rad/s]; 0 = sign law

    def to_flat(self) -> dict[str, float]:
        """Flat parameter names (``x_lam``, ..., ``attitude_boundary``)."""
        return to_flat(self)

    def tunable_names(self, mode: str = "smc") -> list[str]:
        """All 20 flat names (λ, η, k of six surfaces and the two widths)."""
        return list(self.to_flat())


#: Hand-set starting point of the SMC (not in the thesis, which gives no SMC gains); the tuner
#: improves it.
SMC_GAINS = SmcGainSet(
    x=SlidingAxisGains(0.8, 0.5, 0.3),
    y=SlidingAxisGains(0.8, 0.5, 0.3),
    z=SlidingAxisGains(2.0, 2.0, 1.0),
    roll=SlidingAxisGains(8.0, 10.0, 5.0),
    pitch=SlidingAxisGains(8.0, 10.0, 5.0),
    yaw=SlidingAxisGains(4.0, 5.0, 2.0),
    position_boundary=0.3,
    attitude_boundary=0.5,
)


@dataclass(frozen=True)
class LqiWeights:
    """Diagonal weights of the LQI cost (parameters ``lqi_<name>``), horizontal axes and z."""

    position: float = 40.0  # (x_d + r − x_ref)² [1/m²]: the payload's position
    velocity: float = 4.0  # v_d² [s²/m²]
    swing: float = 400.0  # r² [1/m²]
    swing_rate: float = 40.0  # ṙ² [s²/m²]
    integral: float = 10.0  # ξ² [1/(m s)²]
    force: float = 1.0  # F² [1/N²] (R)
    # vertical: stiff enough for terrain following to hold the antenna over a 0.3 m mound at
    # 1 m/s (gpr_terrain: 1.3 cm RMS at 200 / 20 / 100, 0.8 cm at these)
    z_position: float = 2500.0
    z_velocity: float = 200.0
    z_integral: float = 1000.0
    z_force: float = 1.0

    def validate(self) -> None:
        """Raise ``ValueError`` for a negative weight or an input weight that is not > 0."""
        for name in weight_names():
            value = getattr(self, name)
            positive = name.endswith("force")
            if not (math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)):
                raise ValueError(
                    f"parameter 'lqi_{name}' must be a finite number "
                    f"{'> 0' if positive else '>= 0'}, got {value}"
                )


def weight_names() -> list[str]:
    """Return the LQI's weight names, in ``LqiWeights``' order."""
    return [f.name for f in fields(LqiWeights)]


@dataclass(frozen=True)
class LqiGainSet:
    """Gains of mode lqi: the attitude PDs it keeps (Table 6.1's IO) and the LQI's weights."""

    roll: AttitudeGains
    pitch: AttitudeGains
    yaw: AttitudeGains
    lqi: LqiWeights = LqiWeights()

    def to_flat(self) -> dict[str, float]:
        """Flat parameter names (``roll_kp``, ..., ``lqi_position``, ..., ``lqi_z_force``)."""
        return to_flat(self)

    def tunable_names(self, mode: str = "lqi") -> list[str]:
        """Return the ten weights (the attitude PDs stay Table 6.1's)."""
        return [f"lqi_{name}" for name in weight_names()]


LQI_GAINS = LqiGainSet(IO_GAINS.roll, IO_GAINS.pitch, IO_GAINS.yaw)

#: Default gains of each controller mode.
DEFAULT_GAINS: dict[str, Any] = {
    "io": IO_GAINS,
    "fo": FO_GAINS,
    "smc": SMC_GAINS,
    "lqi": LQI_GAINS,
}
