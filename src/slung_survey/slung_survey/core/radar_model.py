"""One radar trace as a 2-D gprMax model in the survey line's vertical plane, ROS-free.

slung never imports gprMax (GPLv3+): it writes gprMax's own input files (hash commands) and runs
``python -m gprMax`` on them as a separate program (``radar_run``).

The model of a trace (gprMax 2-D, TMz: one cell thick, an Ez line source) is the vertical plane
through the antenna's true position along its line: model x runs along the line (``x_local``
metres from the domain's left edge, which lies ``half_width`` behind the antenna), model y up.
In it:

- the ground's surface is the terrain's (``slung_model.terrain``) along that plane, sampled at
  every cell; below it the soil layers (``slung_model.subsurface``) as one column of boxes per
  cell, the staircase an FDTD grid makes of any slope;
- each pipe the plane crosses is a circle (2-D: the pipe taken perpendicular to the line; a
  pipe crossing at an angle is drawn at its crossing, the docs say what that costs);
- the transmitter, a Hertzian dipole fed a Ricker wavelet, ``offset/2`` behind the antenna's
  centre and the receiver ``offset/2`` ahead, both at the antenna's true height.

Discretization follows gprMax's rules (docs/radar.md): a cell of at most a tenth of the
shortest wavelength in the slowest soil, λ_min = c / (3 f_c √εr_max) (a Ricker of centre f_c
carries energy to about 3 f_c); the time window the two-way time to the deepest pipe's far
flank, plus the wavelet's delay; ten PML cells at every edge (gprMax's default).
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import ROUND_HALF_DOWN, Decimal
import math

import numpy as np
from scipy.constants import c as C0  # m/s

from slung_model.subsurface import PVC, PVC_WALL, WATER, Pipe, Subsurface
from slung_model.terrain import Terrain

#: A Ricker wavelet of centre f carries energy to about this many times f.
RICKER_SPAN = 3.0
CELLS_PER_WAVELENGTH = 10
PML_CELLS = 10  # gprMax's default at each edge
#: gprMax's ``ricker`` peaks √2 / f after its start (its waveform's delay).
RICKER_DELAY_PERIODS = math.sqrt(2.0)


@dataclass(frozen=True)
class RadarSettings:
    """The radar and its model: what a user chooses (docs/radar.md)."""

    frequency: float = 400e6  # the antenna's centre frequency [Hz]
    offset: float = 0.1  # transmitter–receiver separation along the line [m]
    half_width: float = 1.1  # the model reaches this far behind and ahead of the antenna [m]
    air_above: float = 0.25  # air above the antenna inside the model (before the PML) [m]
    depth_below: float = 0.4  # soil below the deepest pipe's bottom [m]
    cell: float | None = None  # None: the rule's
    window: float | None = None  # None: the rule's [s]

    def __post_init__(self) -> None:
        for name in ("frequency", "offset", "half_width", "air_above", "depth_below"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"radar {name.replace('_', ' ')} must be > 0, got {value}")
        if self.offset >= self.half_width:
            raise ValueError("the antenna offset must be smaller than the model's half width")


@dataclass(frozen=True)
class ModelGrid:
    """The discretization every trace of a survey shares."""

    cell: float  # m
    window: float  # s
    width: float  # m, along the line, PML included
    height: float  # m, PML included
    below_ground: float  # m of soil under the lowest ground point, PML included


def shortest_wavelength(settings: RadarSettings, subsurface: Subsurface) -> float:
    """Return λ_min = c / (3 f_c √εr_max) [m]."""
    slowest = max(layer.permittivity for layer in subsurface.layers)
    return C0 / (RICKER_SPAN * settings.frequency * math.sqrt(slowest))


def model_grid(
    settings: RadarSettings, subsurface: Subsurface, antenna_height: float, relief: float
) -> ModelGrid:
    """Return the grid every trace of a survey shares.

    The antenna flies at most ``antenna_height`` above the ground, over ground that rises at
    most ``relief`` metres inside one model's width.
    """
    cell = (
        settings.cell
        or math.floor(1000.0 * shortest_wavelength(settings, subsurface) / CELLS_PER_WAVELENGTH)
        / 1000.0
    )
    if cell <= 0.0:
        raise ValueError("the radar's cell would be under 1 mm: lower the frequency")
    deepest = max((p.depth + p.radius for p in subsurface.pipes), default=0.5)
    soil = deepest + settings.depth_below
    pml = PML_CELLS * cell
    height = 2 * pml + settings.air_above + antenna_height + relief + soil
    width = 2 * settings.half_width + 2 * pml
    window = settings.window or _window(settings, subsurface, antenna_height, deepest)
    return ModelGrid(
        cell=cell,
        window=window,
        width=_on_grid(width, cell),
        height=_on_grid(height, cell),
        below_ground=pml + soil,
    )


def _window(settings: RadarSettings, subsurface: Subsurface, height: float, deepest: float):
    """Return the two-way time to the deepest pipe seen from the model's edge, plus the delay."""
    n = math.sqrt(max(layer.permittivity for layer in subsurface.layers))
    slant = math.hypot(deepest, settings.half_width)
    one_way = (math.hypot(height, 0.0) + n * slant) / C0
    return 2.0 * one_way + 2.0 * RICKER_DELAY_PERIODS / settings.frequency


def _on_grid(length: float, cell: float) -> float:
    return math.ceil(length / cell - 1e-9) * cell


@dataclass(frozen=True)
class TracePlace:
    """Where one trace was taken: the antenna's true centre and its line."""

    position: np.ndarray  # (3,) map [m]: the antenna's centre
    along: np.ndarray  # (2,) the line's unit direction in map


def common_commands(grid: ModelGrid, settings: RadarSettings, title: str) -> list[str]:
    """Return the hash commands every model of a survey shares."""
    c = grid.cell
    return [
        f"#title: {title}",
        f"#domain: {grid.width:.4f} {grid.height:.4f} {c:.4f}",
        f"#dx_dy_dz: {c:.4f} {c:.4f} {c:.4f}",
        f"#time_window: {grid.window:.4e}",
        f"#waveform: ricker 1 {settings.frequency:.6e} pulse",
    ]


def layer_materials(subsurface: Subsurface) -> list[str]:
    """Return the ``#material`` of each soil layer (``soil1``…) and of the pipes' PVC and water."""
    materials = [
        f"#material: {layer.permittivity} {layer.conductivity} 1 0 soil{i + 1}"
        for i, layer in enumerate(subsurface.layers)
    ]
    if any(p.material == "pvc_water" for p in subsurface.pipes):
        materials += [
            f"#material: {PVC[0]} {PVC[1]} 1 0 pvc",
            f"#material: {WATER[0]} {WATER[1]} 1 0 water",
        ]
    return materials


def needs_underresolved(subsurface: Subsurface) -> bool:
    """Whether gprMax must be let run a model its resolution check refuses.

    Water (εr 80) inside a PVC pipe would need cells of a tenth of its wavelength, √(80/εr)
    times finer than the soil's: about 3 mm at 400 MHz. The cells follow the soil; the echo
    off the pipe's crown is resolved, the reverberations inside the water are not.
    """
    return any(p.material == "pvc_water" for p in subsurface.pipes)


def trace_commands(
    place: TracePlace,
    grid: ModelGrid,
    settings: RadarSettings,
    terrain: Terrain,
    subsurface: Subsurface,
) -> list[str]:
    """Return one trace's own hash commands: its ground, layers, pipes and antenna."""
    c = grid.cell
    columns = int(round(grid.width / c))
    left = -0.5 * grid.width  # along-line distance of the domain's left edge from the antenna
    s = left + (np.arange(columns) + 0.5) * c
    xy = place.position[:2] + np.outer(s, place.along)
    ground = terrain.height_at(xy[:, 0], xy[:, 1])
    base = float(ground.min()) - grid.below_ground  # map z of the model's y = 0
    commands = soil_boxes(ground - base, subsurface, c)
    for pipe in subsurface.pipes:
        commands += _pipe_commands(pipe, place, terrain, base, left, grid)
    antenna = place.position[2] - base
    centre = -left
    tx, rx = centre - 0.5 * settings.offset, centre + 0.5 * settings.offset
    commands.append(f"#hertzian_dipole: z {tx:.4f} {antenna:.4f} 0 pulse")
    commands.append(f"#rx: {rx:.4f} {antenna:.4f} 0")
    return commands


def cell_index(value: float, cell: float) -> int:
    """Return gprMax's cell index of a coordinate written ``%.4f``: the nearest, halves down."""
    exact = Decimal(float(f"{value:.4f}") / cell)
    return int(exact.quantize(Decimal(1), rounding=ROUND_HALF_DOWN))


def soil_boxes(tops: np.ndarray, subsurface: Subsurface, cell: float) -> list[str]:
    """Return the ``#box`` of each soil layer under a ground of column heights ``tops`` [m].

    A column of ``cell`` width per ground height; the layers' edges in cells as gprMax rounds
    them, and the neighbouring columns with the same cells in one box (the same voxels, built in
    a tenth of the time: gprMax builds a box in Python).
    """
    columns = []
    for top in tops:
        edges = [cell_index(top, cell)]
        for layer in subsurface.layers:
            top = max(top - layer.thickness, 0.0)  # the last layer reaches the model's bottom
            edges.append(cell_index(top, cell))
        columns.append(tuple(edges))
    commands = []
    first = 0
    for i in range(1, len(columns) + 1):
        if i < len(columns) and columns[i] == columns[first]:
            continue
        edges = columns[first]
        for j in range(len(subsurface.layers)):
            top, bottom = edges[j], edges[j + 1]
            if top > bottom:
                commands.append(
                    f"#box: {first * cell:.4f} {bottom * cell:.4f} 0 {i * cell:.4f} "
                    f"{top * cell:.4f} {cell:.4f} soil{j + 1}"
                )
        first = i
    return commands


def _pipe_commands(
    pipe: Pipe, place: TracePlace, terrain: Terrain, base: float, left: float, grid: ModelGrid
) -> list[str]:
    """Return the circles of a pipe the trace's plane crosses inside the model (or none)."""
    s = pipe.crossing(place.position[:2], place.along)
    if s is None or not (left < s < -left):
        return []
    ground = float(terrain.height_at(pipe.x, pipe.y))
    x = s - left
    y = ground - pipe.depth - base
    c = grid.cell
    if pipe.material == "metal":
        return [f"#cylinder: {x:.4f} {y:.4f} 0 {x:.4f} {y:.4f} {c:.4f} {pipe.radius:.4f} pec"]
    return [
        f"#cylinder: {x:.4f} {y:.4f} 0 {x:.4f} {y:.4f} {c:.4f} {pipe.radius:.4f} pvc",
        f"#cylinder: {x:.4f} {y:.4f} 0 {x:.4f} {y:.4f} {c:.4f} {pipe.radius - PVC_WALL:.4f} water",
    ]


def input_file(common: list[str], traces: list[list[str]]) -> str:
    """Return a gprMax input file of ``len(traces)`` models, run by ``gprMax FILE -n N``.

    The shared commands stand once; each model's own commands are chosen by gprMax's
    ``current_model_run`` in a ``#python:`` block (gprMax 4 still reads them, deprecated).
    The block also freezes what gprMax's process holds by then (``gc.freeze``): gprMax runs a
    full ``gc.collect`` after every model, which otherwise walks its thousands of long-lived
    module objects each time.
    """
    body = [repr("\n".join(commands)) for commands in traces]
    return "\n".join(
        common
        + [
            "#python:",
            "import gc",
            "gc.freeze()",
            "MODELS = [",
            *[f"    {text}," for text in body],
            "]",
            "print(MODELS[current_model_run - 1])",
            "#end_python:",
            "",
        ]
    )
