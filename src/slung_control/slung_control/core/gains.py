"""Controller gains (thesis Table 6.1) and their flat parameter names, ROS-free."""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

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
        out = {}
        for axis in POSITION_AXES + ATTITUDE_AXES:
            for key, value in asdict(getattr(self, axis)).items():
                out[f"{axis}_{key}"] = float(value)
        return out

    @classmethod
    def from_flat(cls, flat: dict[str, float], base: "GainSet") -> "GainSet":
        """``base`` with every ``<axis>_<gain>`` entry of ``flat`` replacing its value."""
        updated = {}
        for axis in POSITION_AXES + ATTITUDE_AXES:
            current = getattr(base, axis)
            changes = {f.name: float(flat[f"{axis}_{f.name}"]) for f in fields(current) if f"{axis}_{f.name}" in flat}
            updated[axis] = replace(current, **changes)
        return cls(**updated)

    def tunable_names(self, mode: str) -> list[str]:
        """Flat names PSO tunes: 15 for IO (orders fixed at 1), 24 for FO (thesis §6.2.2)."""
        names = []
        for axis in POSITION_AXES:
            names += [f"{axis}_kp", f"{axis}_ki", f"{axis}_kd"] + ([f"{axis}_xi", f"{axis}_zeta"] if mode == "fo" else [])
        for axis in ATTITUDE_AXES:
            names += [f"{axis}_kp", f"{axis}_kd"] + ([f"{axis}_zeta"] if mode == "fo" else [])
        return names


#: Table 6.1, PSO-tuned integer-order gains.
IO_GAINS = GainSet(
    x=PositionGains(1.1304, 0.0015, 2.7938), y=PositionGains(1.8656, 0.0085, 3.9026),
    z=PositionGains(49.7706, 5.8050, 14.8683),
    roll=AttitudeGains(1.9775, 0.4359), pitch=AttitudeGains(1.9931, 0.2759), yaw=AttitudeGains(0.6598, 0.2866))

#: Table 6.1, PSO-tuned fractional-order gains.
FO_GAINS = GainSet(
    x=PositionGains(1.9620, 0.0113, 3.7783, 0.3326, 1.0108), y=PositionGains(2.3385, 0.0072, 4.1551, 1.2246, 1.0212),
    z=PositionGains(48.4369, 26.3941, 48.4726, 0.9115, 0.5715),
    roll=AttitudeGains(1.5186, 0.4170, 0.9867), pitch=AttitudeGains(1.8250, 0.2152, 1.4381),
    yaw=AttitudeGains(0.8969, 0.0978, 0.9004))

TABLE_6_1 = {"io": IO_GAINS, "fo": FO_GAINS}
