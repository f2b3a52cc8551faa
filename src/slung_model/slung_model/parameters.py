"""Parameter specs and the one table of physical defaults, ROS-free.

A ``ParamSpec`` is a node parameter"s name, default (whose type is the parameter"s type), range
and meaning. Nodes declare them through ``slung_ros.parameters``; offline tools (replay, tuner,
report) resolve the same specs without a node through ``resolve_parameters``, so both build their
core objects from identical values.

``PHYSICAL_PARAMETERS`` is the single place where the defaults of the physical quantities live
(thesis §3.3.2, §6.1.2.3, §6.2.1-6.2.2): every node that models a quantity uses its spec, and the
model's dataclasses (``SlungParams``, ``QDroneActuation``) take their defaults from it.
"""

from __future__ import annotations

from dataclasses import dataclass
import difflib
import math
from typing import Any, Iterable


class ParameterRangeError(ValueError):
    """A parameter is out of its documented range; the message names it."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (its type is the parameter's type), range and meaning."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    length: int | None = None  # for array parameters: required number of elements
    choices: tuple[str, ...] | None = None  # for a word: the ones it may be

    def coerce(self, value: Any) -> Any:
        """Return ``value`` converted to the default's type (int → float), or raise."""
        expected = type(self.default)
        if (
            isinstance(self.default, float)
            and isinstance(value, int)
            and not isinstance(value, bool)
        ):
            return float(value)
        if isinstance(self.default, (list, tuple)):
            if not isinstance(value, (list, tuple)) and not hasattr(value, "__len__"):
                raise ParameterRangeError(f"parameter '{self.name}' must be a list, got {value!r}")
            value = list(value)
            if self.default and isinstance(self.default[0], float):
                value = [_as_float(v) for v in value]
            return value
        if not isinstance(value, expected) or (
            isinstance(value, bool) != isinstance(self.default, bool)
        ):
            raise ParameterRangeError(
                f"parameter '{self.name}' must be of type {expected.__name__}, got {value!r}"
            )
        return value

    def check(self, value: Any) -> None:
        """Raise ``ParameterRangeError`` for a value out of range, not finite, or mis-sized.

        A word must be one of the ``choices`` (the message names the nearest).
        """
        if self.choices is not None and value not in self.choices:
            raise ParameterRangeError(
                f"parameter '{self.name}' must be one of {', '.join(self.choices)}, got "
                f"{value!r}{nearest(str(value), self.choices)}"
            )
        if isinstance(self.default, (list, tuple)):
            if self.length is not None and len(value) != self.length:
                raise ParameterRangeError(
                    f"parameter '{self.name}' must have {self.length} elements, got {len(value)}"
                )
            for item in value:
                if isinstance(item, float) and not math.isfinite(item):
                    raise ParameterRangeError(
                        f"parameter '{self.name}' must be finite, got {_shown(value)}"
                    )
                self._check_bounds(item, value)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, float) and not math.isfinite(value):
                raise ParameterRangeError(f"parameter '{self.name}' must be finite, got {value}")
            self._check_bounds(value, value)

    def _check_bounds(self, item: float, value: Any) -> None:
        """Raise if ``item`` (``value`` or one of its elements) is out of range."""
        if (self.low is not None and item < self.low) or (
            self.high is not None and item > self.high
        ):
            shown = _shown(value) if isinstance(value, (list, tuple)) else value
            raise ParameterRangeError(
                f"parameter '{self.name}' = {shown} is out of range [{self.low}, {self.high}]: "
                f"{self.description}"
            )


def nearest(word: str, words: Iterable[str]) -> str:
    """Return "; did you mean 'X'?" for the closest of ``words`` to ``word`` (or nothing)."""
    close = difflib.get_close_matches(word, list(words), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def _shown(values) -> str:
    """Return a list parameter as an error shows it: whole if short, else its first elements."""
    values = list(values)
    if len(values) <= 12:
        return str(values)
    return f"[{', '.join(map(str, values[:12]))}, … ({len(values)} elements)]"


def _as_float(value: Any) -> Any:
    return float(value) if isinstance(value, int) and not isinstance(value, bool) else value


#: Physical quantities several nodes model: one name, one meaning, one range, one default
#: everywhere (the plant's value is the one the controller, tracker and EKF use too).
PHYSICAL_PARAMETERS = {
    spec.name: spec
    for spec in (
        ParamSpec("drone_mass", 1.1, "drone mass M [kg]", 0.01, 100.0),
        ParamSpec("payload_mass", 0.175, "payload mass m [kg]", 0.001, 100.0),
        ParamSpec("cable_length", 1.0, "cable length L [m]", 0.05, 20.0),
        ParamSpec(
            "damping",
            0.0073,
            "Rayleigh dissipation b on the drone-payload relative velocity [N s/m]",
            0.0,
            10.0,
        ),
        ParamSpec("gravity", 9.81, "gravitational acceleration g [m/s^2]", 0.1, 30.0),
        ParamSpec("kf", 5.11, "maximum thrust per motor Kf [N]", 0.01, 100.0),
        ParamSpec("kt", 0.0487, "torque per propeller Kt [N m]", 1e-5, 10.0),
        ParamSpec(
            "l_roll", 0.2, "motor centre distance along body y L_roll [m] (assumed)", 0.01, 5.0
        ),
        ParamSpec(
            "l_pitch", 0.2, "motor centre distance along body x L_pitch [m] (assumed)", 0.01, 5.0
        ),
        ParamSpec("inertia_x", 0.01, "drone inertia Ix [kg m^2]", 1e-5, 10.0),
        ParamSpec("inertia_y", 0.0082, "drone inertia Iy [kg m^2]", 1e-5, 10.0),
        ParamSpec("inertia_z", 0.0148, "drone inertia Iz [kg m^2]", 1e-5, 10.0),
        ParamSpec(
            "rpm",
            600.0,
            "LiDAR head speed [rpm]; 600 rpm = 10 Hz scans, 0.2° azimuth step",
            300.0,
            1200.0,
        ),
        ParamSpec("ground_height", 0.0, "height of the ground plane in map [m]", -100.0, 100.0),
        ParamSpec(
            "ground_slope",
            [0.0, 0.0],
            "rise of the ground per metre along map x, y (0.1: a 10 % slope)",
            -2.0,
            2.0,
            2,
        ),
        ParamSpec(
            "ground_mounds",
            [0.0, 0.0, 0.0, 1.0],
            "Gaussian mounds on the ground: x y height radius [m] per mound (height 0: none)",
            -10000.0,
            10000.0,
        ),
        ParamSpec("ground_grid", "", "heights to add on a grid: a .npy or .csv file ('' none)"),
        ParamSpec(
            "ground_grid_origin",
            [0.0, 0.0],
            "map x, y of the ground grid's first sample [m]",
            -10000.0,
            10000.0,
            2,
        ),
        ParamSpec("ground_grid_resolution", 1.0, "ground grid spacing [m]", 0.001, 1000.0),
        ParamSpec(
            "box_size",
            [0.2, 0.2, 0.15],
            "payload box size x, y, z (z along the cable) [m]",
            0.01,
            5.0,
            3,
        ),
        ParamSpec(
            "sensing",
            "lab",
            "how the drone is located: lab (motion capture + IMU) or outdoor (RTK GNSS + IMU, "
            "the controllers on the EKF's state)",
            choices=("lab", "outdoor"),
        ),
        ParamSpec(
            "datum",
            [46.5197, 6.5657, 422.3],
            "map's origin: latitude, longitude [deg, WGS-84], height above the ellipsoid [m] "
            "(not above sea level: the default is Lake Geneva's shore, 372 m above sea level "
            "and 50.3 m of geoid)",
            -180.0,
            100000.0,
            3,
        ),
    )
}


def physical(*names: str) -> tuple[ParamSpec, ...]:
    """Return the shared specs of the named physical quantities."""
    return tuple(PHYSICAL_PARAMETERS[name] for name in names)


def default(name: str) -> Any:
    """Return the default of the physical quantity ``name`` (the table's one value)."""
    return PHYSICAL_PARAMETERS[name].default


def resolve_parameters(
    specs: Iterable[ParamSpec], overrides: dict[str, Any], who: str
) -> dict[str, Any]:
    """Return a node's parameter values without a node: defaults, then checked ``overrides``.

    What the offline tools (replay, tuner, report) use to configure the same core objects as
    the node. Unknown names raise ``ParameterRangeError`` naming them.
    """
    overrides = dict(overrides)
    values = {}
    for spec in specs:
        value = spec.coerce(overrides.pop(spec.name)) if spec.name in overrides else spec.default
        spec.check(value)
        values[spec.name] = list(value) if isinstance(value, (list, tuple)) else value
    overrides.pop("use_sim_time", None)
    if overrides:
        raise ParameterRangeError(f"unknown {who} parameter(s): {', '.join(sorted(overrides))}")
    return values
