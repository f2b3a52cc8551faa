"""What lies under the ground: soil layers and buried pipes, ROS-free.

A scenario's ``subsurface:`` section (docs/radar.md)::

    subsurface:
      layers:          # from the ground's surface down; the last one goes on for ever
        - {thickness: 0.3, permittivity: 6.0, conductivity: 0.005}
        - {permittivity: 9.0, conductivity: 0.01}
      pipes:
        - {x: 2.0, y: 1.0, depth: 0.4, radius: 0.05, heading: 90.0, material: metal}

The ground's surface is the terrain's (``slung_model.terrain``): a layer's top follows it, at the
summed thickness of the layers above. A pipe is a straight cylinder through the map point
(``x``, ``y``) heading ``heading`` degrees from map x towards y (ENU, REP-103), its axis
``depth`` metres below the ground there (``heading`` 0 when not given); ``material`` is
``metal`` (a perfect conductor, the default) or ``pvc_water`` (a PVC wall of ``PVC_WALL``
around water). Relative permittivity εr and
conductivity σ [S/m] are what an FDTD model of ground-penetrating radar takes (gprMax's
``#material``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from .parameters import ParameterRangeError

#: The pipes' materials: metal, or a water-filled PVC pipe.
PIPE_MATERIALS = ("metal", "pvc_water")
#: The PVC wall of a ``pvc_water`` pipe [m], and the two media's εr and σ [S/m].
PVC_WALL = 0.005
PVC = (3.0, 0.0)
WATER = (80.0, 0.05)
#: The soil when a scenario says nothing: one half-space of a damp sandy soil.
DEFAULT_SOIL = (6.0, 0.005)


@dataclass(frozen=True)
class SoilLayer:
    """One soil layer: its thickness (``inf`` for the last), εr and σ [S/m]."""

    thickness: float
    permittivity: float
    conductivity: float


@dataclass(frozen=True)
class Pipe:
    """A buried straight pipe (module docstring)."""

    x: float
    y: float
    depth: float  # of its axis below the ground above it [m]
    radius: float  # outer [m]
    heading: float  # of its axis, degrees from map x towards y
    material: str

    @property
    def direction(self) -> np.ndarray:
        """The unit vector along the pipe's axis in the map's x-y plane."""
        a = math.radians(self.heading)
        return np.array([math.cos(a), math.sin(a)])

    def crossing(self, start: np.ndarray, along: np.ndarray) -> float | None:
        """Return the distance along the line ``start + s·along`` where it crosses the pipe.

        None when the line runs parallel to the pipe (within 1e-9).
        """
        d = self.direction
        cross = along[0] * d[1] - along[1] * d[0]
        if abs(cross) < 1e-9:
            return None
        offset = np.array([self.x, self.y]) - start
        return float((offset[0] * d[1] - offset[1] * d[0]) / cross)


@dataclass(frozen=True)
class Subsurface:
    """The soil layers and the pipes."""

    layers: tuple[SoilLayer, ...]
    pipes: tuple[Pipe, ...]

    def layer_at_depth(self, depth: float) -> SoilLayer:
        """Return the layer ``depth`` metres below the surface."""
        top = 0.0
        for layer in self.layers:
            if depth < top + layer.thickness:
                return layer
            top += layer.thickness
        return self.layers[-1]

    def to_dict(self) -> dict:
        """Return the section as a scenario holds it (the inverse of ``subsurface_from_dict``)."""
        layers = []
        for layer in self.layers:
            entry = {"permittivity": layer.permittivity, "conductivity": layer.conductivity}
            if math.isfinite(layer.thickness):
                entry = {"thickness": layer.thickness, **entry}
            layers.append(entry)
        pipes = [
            {
                "x": p.x,
                "y": p.y,
                "depth": p.depth,
                "radius": p.radius,
                "heading": p.heading,
                "material": p.material,
            }
            for p in self.pipes
        ]
        return {"layers": layers, "pipes": pipes}


LAYER_FIELDS = ("thickness", "permittivity", "conductivity")
PIPE_FIELDS = ("x", "y", "depth", "radius", "heading", "material")


def _number(
    entry: dict, key: str, where: str, low: float, high: float, default: float | None = None
) -> float:
    value = entry.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterRangeError(f"{where}: '{key}' must be a number, got {value!r}")
    value = float(value)
    if not (low <= value <= high):
        raise ParameterRangeError(f"{where}: '{key}' must lie in [{low}, {high}], got {value}")
    return value


def _fields(entry, allowed: tuple[str, ...], where: str) -> dict:
    if not isinstance(entry, dict):
        raise ParameterRangeError(f"{where} must be a mapping of {', '.join(allowed)}")
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        raise ParameterRangeError(
            f"{where} has no field(s) {', '.join(unknown)} (its fields: {', '.join(allowed)})"
        )
    return entry


def _layer(entry, index: int, last: bool) -> SoilLayer:
    where = f"subsurface layer {index + 1}"
    entry = _fields(entry, LAYER_FIELDS, where)
    if last and "thickness" not in entry:
        thickness = math.inf
    else:
        thickness = _number(entry, "thickness", where, 1e-3, 100.0)
    return SoilLayer(
        thickness,
        _number(entry, "permittivity", where, 1.0, 81.0),
        _number(entry, "conductivity", where, 0.0, 10.0),
    )


def _pipe(entry, index: int) -> Pipe:
    where = f"subsurface pipe {index + 1}"
    entry = _fields(entry, PIPE_FIELDS, where)
    material = entry.get("material", "metal")
    if material not in PIPE_MATERIALS:
        raise ParameterRangeError(
            f"{where}: 'material' must be one of {', '.join(PIPE_MATERIALS)}, got {material!r}"
        )
    pipe = Pipe(
        _number(entry, "x", where, -1e4, 1e4),
        _number(entry, "y", where, -1e4, 1e4),
        _number(entry, "depth", where, 0.0, 100.0),
        _number(entry, "radius", where, 0.005, 5.0),
        _number(entry, "heading", where, -360.0, 360.0, default=0.0),
        material,
    )
    if pipe.depth <= pipe.radius:
        raise ParameterRangeError(
            f"{where}: its axis at depth {pipe.depth} m puts the pipe (radius {pipe.radius} m) "
            "through the ground's surface; bury it deeper than its radius"
        )
    if material == "pvc_water" and pipe.radius <= 2 * PVC_WALL:
        raise ParameterRangeError(f"{where}: a PVC pipe needs a radius > {2 * PVC_WALL} m")
    return pipe


def subsurface_from_dict(section: dict | None) -> Subsurface:
    """Return the subsurface of a scenario's ``subsurface:`` section (None: the default soil).

    Raises ``ParameterRangeError`` naming the layer, pipe and field at fault.
    """
    section = _fields(section or {}, ("layers", "pipes"), "the subsurface section")
    raw_layers = section.get("layers") or [
        {"permittivity": DEFAULT_SOIL[0], "conductivity": DEFAULT_SOIL[1]}
    ]
    raw_pipes = section.get("pipes") or []
    if not isinstance(raw_layers, list) or not isinstance(raw_pipes, list):
        raise ParameterRangeError("the subsurface's 'layers' and 'pipes' must be lists")
    layers = tuple(
        _layer(entry, i, i == len(raw_layers) - 1) for i, entry in enumerate(raw_layers)
    )
    pipes = tuple(_pipe(entry, i) for i, entry in enumerate(raw_pipes))
    return Subsurface(layers, pipes)
