"""The ground under the vehicle: one height field z = h(x, y) in ``map``, its gradient. ROS-free.

    h(x, y) = h₀ + s_x x + s_y y + Σᵢ aᵢ exp(−((x − xᵢ)² + (y − yᵢ)²) / (2 σᵢ²)) + g(x, y)

h₀ is ``ground_height``, (s_x, s_y) ``ground_slope`` (rise per metre: a 10 % slope along x is
[0.1, 0]), the mounds ``ground_mounds`` (x, y, height a, radius σ, four numbers each; a mound of
height 0 is none) and g a grid of heights read from ``ground_grid`` (``.npy``, or ``.csv`` of
rows along y), ``ground_grid_resolution`` metres apart from ``ground_grid_origin`` (the map
position of its first sample), interpolated bilinearly (tested against scipy's
``RegularGridInterpolator``), with the bilinear patch's own derivatives as its gradient;
beyond its edge the grid holds its edge value.
Everything that touches the ground builds the same ``Terrain`` from the same parameters
(``terrain_from_parameters``), so the plant, the LiDAR and the report see one ground.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
import pathlib

import numpy as np

from .parameters import ParameterRangeError, default

MOUND_FIELDS = 4  # x, y, height, radius
MARCH_STEPS = 1000  # most a ray marches (a ray grazing the ground converges slowest)
HIT_TOLERANCE = 1e-5  # m: the march ends this near the ground
NEWTON_GAP = 0.1  # m: nearer the ground than this, Newton's steps finish the march
NEWTON_REACH = 4.0  # a Newton step is at most this many safe steps
#: The physical parameters (``parameters.PHYSICAL_PARAMETERS``) that make the ground.
TERRAIN_PARAMETERS = (
    "ground_height",
    "ground_slope",
    "ground_mounds",
    "ground_grid",
    "ground_grid_origin",
    "ground_grid_resolution",
)


@dataclass(frozen=True, eq=False)
class HeightGrid:
    """Heights on a regular grid: ``heights[i, j]`` at (origin_x + i·res, origin_y + j·res)."""

    heights: np.ndarray  # (nx, ny) [m]
    origin: tuple[float, float]
    resolution: float

    def __post_init__(self) -> None:
        h = np.asarray(self.heights, dtype=float)
        if h.ndim != 2 or min(h.shape) < 2:
            raise ParameterRangeError(f"a ground grid needs at least 2 × 2 heights, got {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ParameterRangeError("a ground grid must hold finite heights only")
        if not (self.resolution > 0.0 and np.isfinite(self.resolution)):
            raise ParameterRangeError(
                f"parameter 'ground_grid_resolution' must be > 0, got {self.resolution}"
            )
        object.__setattr__(self, "heights", h)

    def _cell(self, x, y):
        """Return each point's cell (i, j), its place (u, v) in it, and whether it is inside."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        size = np.array(self.heights.shape) - 1
        gx = np.clip((x - self.origin[0]) / self.resolution, 0.0, size[0])
        gy = np.clip((y - self.origin[1]) / self.resolution, 0.0, size[1])
        inside = (
            (gx == (x - self.origin[0]) / self.resolution),
            (gy == (y - self.origin[1]) / self.resolution),
        )
        i = np.minimum(np.floor(gx).astype(int), size[0] - 1)
        j = np.minimum(np.floor(gy).astype(int), size[1] - 1)
        return i, j, gx - i, gy - j, inside

    def _corners(self, i, j):
        h = self.heights
        return h[i, j], h[i + 1, j], h[i, j + 1], h[i + 1, j + 1]

    def height(self, x, y) -> np.ndarray:
        """Return the bilinear height at (x, y) [m]."""
        i, j, u, v, _ = self._cell(x, y)
        h00, h10, h01, h11 = self._corners(i, j)
        return (1 - u) * (1 - v) * h00 + u * (1 - v) * h10 + (1 - u) * v * h01 + u * v * h11

    def gradient(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Return (∂g/∂x, ∂g/∂y) of the bilinear patch; zero across an edge the grid holds."""
        i, j, u, v, (in_x, in_y) = self._cell(x, y)
        h00, h10, h01, h11 = self._corners(i, j)
        dx = ((1 - v) * (h10 - h00) + v * (h11 - h01)) / self.resolution
        dy = ((1 - u) * (h01 - h00) + u * (h11 - h10)) / self.resolution
        return np.where(in_x, dx, 0.0), np.where(in_y, dy, 0.0)


@dataclass(frozen=True)
class Terrain:
    """The height field h(x, y): base height, plane slope, Gaussian mounds, an optional grid."""

    height: float = 0.0
    slope: tuple[float, float] = (0.0, 0.0)
    mounds: tuple[tuple[float, float, float, float], ...] = ()
    grid: HeightGrid | None = field(default=None)

    def __post_init__(self) -> None:
        for x, y, a, sigma in self.mounds:
            if not (sigma > 0.0 and np.all(np.isfinite([x, y, a, sigma]))):
                raise ParameterRangeError(
                    f"a ground mound needs finite x, y, height and a radius > 0, got "
                    f"{[x, y, a, sigma]}"
                )

    @property
    def flat(self) -> bool:
        """Say whether the ground is the plane z = ``height``."""
        return self.slope == (0.0, 0.0) and not self.mounds and self.grid is None

    def height_at(self, x, y) -> np.ndarray:
        """Return h(x, y) [m] (arrays broadcast)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        h = self.height + self.slope[0] * x + self.slope[1] * y
        for mx, my, a, sigma in self.mounds:
            h = h + a * np.exp(-((x - mx) ** 2 + (y - my) ** 2) / (2.0 * sigma**2))
        if self.grid is not None:
            h = h + self.grid.height(x, y)
        return h

    def gradient_at(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Return (∂h/∂x, ∂h/∂y) at (x, y)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        gx = np.full(np.broadcast(x, y).shape, self.slope[0])
        gy = np.full(gx.shape, self.slope[1])
        for mx, my, a, sigma in self.mounds:
            bump = a * np.exp(-((x - mx) ** 2 + (y - my) ** 2) / (2.0 * sigma**2))
            gx = gx - bump * (x - mx) / sigma**2
            gy = gy - bump * (y - my) / sigma**2
        if self.grid is not None:
            dx, dy = self.grid.gradient(x, y)
            gx, gy = gx + dx, gy + dy
        return gx, gy

    def max_gradient(self) -> float:
        """Return a bound on |∇h| over the whole plane (the ray march's safe step)."""
        return self._gradient_bound

    @cached_property
    def _gradient_bound(self) -> float:
        bound = float(np.hypot(*self.slope))
        bound += sum(abs(a) / sigma * np.exp(-0.5) for _, _, a, sigma in self.mounds)
        if self.grid is not None:
            h, res = self.grid.heights, self.grid.resolution
            bound += float(
                np.hypot(np.abs(np.diff(h, axis=0)).max(), np.abs(np.diff(h, axis=1)).max()) / res
            )
        return bound

    @cached_property
    def _bump_bounds(self) -> tuple[float, float]:
        """Return the lowest and highest that mounds and grid add to the plane [m]."""
        low = sum(min(a, 0.0) for _, _, a, _ in self.mounds)
        high = sum(max(a, 0.0) for _, _, a, _ in self.mounds)
        if self.grid is not None:
            low, high = low + self.grid.heights.min(), high + self.grid.heights.max()
        return low, high

    def first_hit(self, origins, directions, max_range: float) -> np.ndarray:
        """Return the distance along each ray to the ground (inf: none within ``max_range``).

        ``origins`` and ``directions`` (unit) broadcast to (..., 3). Flat ground: the plane's
        closed form. Otherwise the ray is marched along f(t) = o_z + t d_z − h(o + t d) with the
        step f / (−d_z + G |d_xy|), G ≥ |∇h| (``max_gradient``): f cannot fall faster than that,
        so no step passes the first crossing (a ray grazing a mound meets the mound, not the
        ground behind it). Within ``NEWTON_GAP`` of the ground Newton's steps on f finish it, to
        ``HIT_TOLERANCE``.
        """
        o, d = np.broadcast_arrays(np.asarray(origins, float), np.asarray(directions, float))
        shape = o.shape[:-1]
        o, d = o.reshape(-1, 3), d.reshape(-1, 3)
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.flat:
                t = np.where(d[:, 2] < 0.0, (self.height - o[:, 2]) / d[:, 2], np.inf)
                return np.where(t > 0.0, t, np.inf).reshape(shape)
        rate = np.maximum(-d[:, 2] + self.max_gradient() * np.hypot(d[:, 0], d[:, 1]), 1e-9)
        # h lies between the plane plus the bumps' lowest and highest: the crossing lies where
        # the ray crosses that band, in [first, last]; a ray that never enters it hits nothing
        low, high = self._bump_bounds
        plane_gap = o[:, 2] - self.height - self.slope[0] * o[:, 0] - self.slope[1] * o[:, 1]
        closing = -(d[:, 2] - self.slope[0] * d[:, 0] - self.slope[1] * d[:, 1])
        above_band = np.maximum(plane_gap - high, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            first = np.where(
                closing > 0.0, above_band / closing, np.where(above_band > 0, np.inf, 0.0)
            )
            last = np.where(closing > 0.0, (plane_gap - low) / closing, np.inf)
        t = np.where(np.isfinite(first), first, 0.0)
        p = o + t[:, None] * d
        gap = p[:, 2] - self.height_at(p[:, 0], p[:, 1])
        hit = np.where(np.abs(gap) < HIT_TOLERANCE, t, np.inf)
        limit = np.minimum(last, max_range)
        # a ray that starts under the ground sees nothing
        active = np.flatnonzero((gap >= HIT_TOLERANCE) & (first <= limit))
        for _ in range(MARCH_STEPS):
            if not active.size:
                break
            step = gap[active] / rate[active]
            near = gap[active] < NEWTON_GAP  # close: Newton's steps, from either side
            if near.any():
                k = active[near]
                gx, gy = self.gradient_at(*(o[k, :2] + t[k, None] * d[k, :2]).T)
                slope = d[k, 2] - gx * d[k, 0] - gy * d[k, 1]  # df/dt
                reach = NEWTON_REACH * np.abs(step[near])
                newton = np.clip(-gap[k] / slope, -reach, reach)
                step[near] = np.where(slope < 0.0, newton, step[near])
            t[active] += step
            p = o[active] + t[active, None] * d[active]
            gap[active] = p[:, 2] - self.height_at(p[:, 0], p[:, 1])
            done = np.abs(gap[active]) < HIT_TOLERANCE
            hit[active[done]] = t[active[done]]
            gone = (t[active] > limit[active]) & (gap[active] > 0.0)  # past it, above ground
            active = active[~done & ~gone]
        hit[hit > max_range] = np.inf
        return hit.reshape(shape)

    def normal_at(self, x, y) -> np.ndarray:
        """Return the upward unit normal (−∂h/∂x, −∂h/∂y, 1)/‖·‖, shape (..., 3)."""
        gx, gy = self.gradient_at(x, y)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)


def mounds_from_flat(flat: list[float]) -> tuple[tuple[float, float, float, float], ...]:
    """Return the mounds of ``ground_mounds`` (x y height radius ...); height 0 is no mound."""
    if len(flat) % MOUND_FIELDS:
        raise ParameterRangeError(
            f"parameter 'ground_mounds' must hold groups of {MOUND_FIELDS} numbers "
            f"(x y height radius), got {len(flat)}"
        )
    groups = (tuple(float(v) for v in flat[i : i + 4]) for i in range(0, len(flat), 4))
    return tuple(g for g in groups if g[2] != 0.0)


def load_grid(path: str | pathlib.Path) -> np.ndarray:
    """Read a grid of heights: ``.npy`` (nx, ny), or ``.csv`` whose rows run along y."""
    path = pathlib.Path(path)
    try:
        if path.suffix == ".npy":
            return np.load(path, allow_pickle=False)
        if path.suffix == ".csv":
            return np.loadtxt(path, delimiter=",", ndmin=2).T
    except (OSError, ValueError) as exc:
        raise ParameterRangeError(f"parameter 'ground_grid': cannot read {path}: {exc}") from exc
    raise ParameterRangeError(f"parameter 'ground_grid' must be a .npy or .csv file, got {path}")


def terrain_from_parameters(values: dict) -> Terrain:
    """Return the ``Terrain`` of the physical parameters ``ground_*`` in ``values``.

    A parameter ``values`` lacks (a bag recorded before it, a partial mapping) takes its
    default.
    """
    p = {name: values.get(name, default(name)) for name in TERRAIN_PARAMETERS}
    grid = None
    if p.get("ground_grid"):
        grid = HeightGrid(
            load_grid(p["ground_grid"]),
            tuple(p["ground_grid_origin"]),
            float(p["ground_grid_resolution"]),
        )
    return Terrain(
        float(p["ground_height"]),
        tuple(float(v) for v in p["ground_slope"]),
        mounds_from_flat(p["ground_mounds"]),
        grid,
    )
