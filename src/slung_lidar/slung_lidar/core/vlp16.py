"""A Velodyne VLP-16 looking at the slung payload (thesis §4.1.1), ROS-free and vectorized.

Scan pattern (docs/thesis-reference.md, "VLP-16"): 16 lasers at −15…+15° in the real firing order,
one firing cycle every 55.296 µs with 2.304 µs between lasers; the head turns at ``rpm``
(300-1200), so the azimuth step is rpm/60 · 360° · 55.296 µs (0.2° at 600 rpm, 1808 columns, 28.9k
rays per turn).
Point coordinates follow the Velodyne convention in ``lidar_link``:
x = r cos ω sin α, y = r cos ω cos α, z = r sin ω (ω elevation, α azimuth, spin axis z).

Mounting (thesis §4.1.1, docs/architecture.md "Frames"): the spin axis is the drone's x axis, so
the beams fan out along x and sweep the y-z plane; lidar_link → base_link is x_l = −z_b, y_l = y_b,
z_l = x_b, at ``mount_offset`` from the drone origin.

The scene is the payload box (its z axis along the cable, towards the drone), the cable (a thin
cylinder) and the ground: the plane z = ``ground_height`` of ``map``, or the height field of
``slung_model.terrain`` (``Terrain.first_hit``). Every firing column is cast from the drone pose
interpolated at its own firing time, so a moving payload is smeared as in a real sweep.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from slung_model.frames import LIDAR_MOUNT_OFFSET, R_BASE_LIDAR  # noqa: F401 - public here too
from slung_model.rotations import rotation_matrices
from slung_model.terrain import Terrain

#: Elevation [deg] of laser id 0..15, which is also the firing order (VLP-16 manual).
ELEVATIONS_DEG = (
    -15.0,
    1.0,
    -13.0,
    3.0,
    -11.0,
    5.0,
    -9.0,
    7.0,
    -7.0,
    9.0,
    -5.0,
    11.0,
    -3.0,
    13.0,
    -1.0,
    15.0,
)
FIRING_CYCLE_S = 55.296e-6
LASER_SPACING_S = 2.304e-6

HIT_NONE, HIT_GROUND, HIT_BOX, HIT_CABLE = 0, 1, 2, 3
INTENSITY = {HIT_GROUND: 15.0, HIT_BOX: 90.0, HIT_CABLE: 40.0}


@dataclass(frozen=True)
class Vlp16Config:
    """Sensor parameters."""

    rpm: float = 600.0
    range_noise: float = 0.015  # m, 1σ along the beam
    min_range: float = 0.5  # m, blind zone
    max_range: float = 100.0  # m
    mount_offset: tuple[float, float, float] = LIDAR_MOUNT_OFFSET  # m, lidar origin in base_link

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range parameter."""
        if not 300.0 <= self.rpm <= 1200.0:
            raise ValueError(f"parameter 'rpm' must be in [300, 1200], got {self.rpm}")
        if not self.range_noise >= 0.0:
            raise ValueError(f"parameter 'range_noise' must be >= 0, got {self.range_noise}")
        if not 0.0 <= self.min_range < self.max_range <= 200.0:
            raise ValueError("parameters 'min_range' and 'max_range' need 0 <= min < max <= 200 m")

    @property
    def period(self) -> float:
        """Time of one revolution [s]."""
        return 60.0 / self.rpm


@dataclass(frozen=True)
class SceneConfig:
    """What the beams can hit."""

    box_size: tuple[float, float, float] = (
        0.2,
        0.2,
        0.15,
    )  # m, payload box x, y, z (z along the cable)
    cable_radius: float = 0.003  # m
    ground_z: float = 0.0  # m, height of the ground plane in map
    terrain: Terrain | None = None  # uneven ground (slopes, mounds, a grid); None: the plane

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range parameter."""
        if not all(0.0 < s < 5.0 for s in self.box_size):
            raise ValueError(
                f"parameter 'box_size' must hold 3 sizes in (0, 5) m, got {self.box_size}"
            )
        if not 0.0 <= self.cable_radius < 0.1:
            raise ValueError(
                f"parameter 'cable_radius' must be in [0, 0.1) m, got {self.cable_radius}"
            )


@dataclass(frozen=True)
class ScanPattern:
    """Firing times and beam directions of one revolution (C columns × 16 lasers)."""

    column_time: np.ndarray  # (C,) s from scan start
    time: np.ndarray  # (C, 16) s from scan start
    ring: np.ndarray  # (16,) ring index 0..15 from bottom to top (velodyne driver)
    direction: np.ndarray  # (C, 16, 3) unit vectors in lidar_link
    azimuth_step_deg: float

    def columns(self, start: int, stop: int) -> ScanPattern:
        """Return the pattern of columns ``start``..``stop`` − 1 (times still from scan start)."""
        return ScanPattern(
            self.column_time[start:stop],
            self.time[start:stop],
            self.ring,
            self.direction[start:stop],
            self.azimuth_step_deg,
        )


def scan_pattern(rpm: float) -> ScanPattern:
    """Return the VLP-16's firing pattern for one revolution at ``rpm``."""
    columns = int(round(60.0 / rpm / FIRING_CYCLE_S))
    column_time = np.arange(columns) * FIRING_CYCLE_S
    time = column_time[:, None] + np.arange(16)[None, :] * LASER_SPACING_S
    deg_per_s = rpm / 60.0 * 360.0
    azimuth = np.radians(time * deg_per_s)
    elevation = np.radians(np.array(ELEVATIONS_DEG))[None, :]
    direction = np.stack(
        [
            np.cos(elevation) * np.sin(azimuth),
            np.cos(elevation) * np.cos(azimuth),
            np.broadcast_to(np.sin(elevation), azimuth.shape),
        ],
        axis=-1,
    )
    ring = np.argsort(np.argsort(ELEVATIONS_DEG)).astype(np.uint16)  # rank of the elevation
    return ScanPattern(column_time, time, ring, direction, deg_per_s * FIRING_CYCLE_S)


def box_rotations(drone: np.ndarray, payload: np.ndarray) -> np.ndarray:
    """Return (N, 3, 3): box z along the cable (payload → drone), box x ⟂ it from world x."""
    up = drone - payload
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    ref = np.broadcast_to(np.array([1.0, 0.0, 0.0]), up.shape)
    x = ref - np.sum(ref * up, axis=1, keepdims=True) * up
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(up, x)
    return np.stack([x, y, up], axis=2)


@dataclass
class ScanTrajectory:
    """Drone pose and payload position at every firing column (interpolated by the caller)."""

    drone_position: np.ndarray  # (C, 3) map
    drone_rotation: np.ndarray  # (C, 3, 3) base_link → map
    payload_position: np.ndarray  # (C, 3) map


@dataclass
class Scan:
    """One revolution's returns (only rays that hit something inside the range limits)."""

    points: np.ndarray  # (M, 3) float32 in lidar_link
    intensity: np.ndarray  # (M,) float32
    ring: np.ndarray  # (M,) uint16
    time: np.ndarray  # (M,) float32, s from scan start
    hit: np.ndarray  # (M,) what was hit (HIT_*), for tests and diagnostics; not published

    @classmethod
    def join(cls, parts: list[Scan]) -> Scan:
        """Return the returns of ``parts`` (consecutive column ranges of one revolution) as one."""
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in SCAN_FIELDS))


SCAN_FIELDS = ("points", "intensity", "ring", "time", "hit")


def blackout_windows(flat: list[float]) -> list[tuple[float, float]]:
    """Return the (start, end) sim-time windows [s] of a flat [start end ...] list (a parameter).

    A window whose end is not after its start is empty (the default [0, 0]: no blackout).
    """
    if len(flat) % 2:
        raise ValueError(
            f"parameter 'blackout' must hold pairs of numbers (start end), got {len(flat)}"
        )
    return [(a, b) for a, b in zip(flat[::2], flat[1::2]) if b > a]


def without_blackout(scan: Scan, start_s: float, windows: list[tuple[float, float]]) -> Scan:
    """Return ``scan`` without the returns fired inside a blackout window (sim time [s])."""
    if not windows or not len(scan.time):
        return scan
    fired = start_s + scan.time.astype(float)
    dark = np.zeros(len(fired), dtype=bool)
    for low, high in windows:
        dark |= (fired >= low) & (fired < high)
    if not dark.any():
        return scan
    keep = ~dark
    return Scan(
        scan.points[keep], scan.intensity[keep], scan.ring[keep], scan.time[keep], scan.hit[keep]
    )


def cast(
    pattern: ScanPattern,
    trajectory: ScanTrajectory,
    sensor: Vlp16Config,
    scene: SceneConfig,
    rng: np.random.Generator,
    noise: np.ndarray | None = None,
) -> Scan:
    """Ray-cast one revolution against box, cable and ground; one batched computation.

    ``noise``: the (C, 16) range noise [m] to add (default: drawn from ``rng``). A revolution
    cast in column ranges, each with its slice of one draw for the whole revolution, returns
    exactly what one cast of it returns (``Scan.join``; the columns do not interact).
    """
    rot_wl = trajectory.drone_rotation @ R_BASE_LIDAR  # (C, 3, 3)
    origin = trajectory.drone_position + trajectory.drone_rotation @ np.asarray(
        sensor.mount_offset
    )
    d = pattern.direction @ rot_wl.transpose(0, 2, 1)  # (C, 16, 3) map
    o = origin[:, None, :]  # (C, 1, 3)
    best = np.full(d.shape[:2], np.inf)
    kind = np.zeros(d.shape[:2], dtype=np.uint8)

    def keep(t: np.ndarray, what: int) -> None:
        closer = t < best
        best[closer] = t[closer]
        kind[closer] = what

    with np.errstate(divide="ignore", invalid="ignore"):
        if scene.terrain is None or scene.terrain.flat:
            t_ground = np.where(d[..., 2] < 0.0, (scene.ground_z - o[..., 2]) / d[..., 2], np.inf)
            t_ground = np.where(t_ground > 0.0, t_ground, np.inf)
        else:
            t_ground = scene.terrain.first_hit(o, d, sensor.max_range)
        keep(t_ground, HIT_GROUND)
        # only rays pointing within the payload's (and cable's) angular extent can hit them
        to_payload = trajectory.payload_position - origin
        distance_to_payload = np.linalg.norm(to_payload, axis=1)
        cos_to_payload = (d @ (to_payload / distance_to_payload[:, None])[:, :, None])[..., 0]
        reach = np.linalg.norm(np.asarray(scene.box_size)) * 0.5 + scene.cable_radius
        cos_limit = np.cos(
            np.minimum(np.arcsin(np.minimum(reach / distance_to_payload, 1.0)) + 0.02, np.pi)
        )
        near_box = cos_to_payload >= cos_limit[:, None]
        if near_box.any():
            keep(_where(near_box, _box_hits(o, d, trajectory, scene, near_box)), HIT_BOX)
        if scene.cable_radius > 0.0:
            # a return from the cable at range >= min_range comes from a ray within this angle of
            # it
            offset = float(np.linalg.norm(sensor.mount_offset)) + scene.cable_radius + 0.01
            cable_angle = np.arcsin(min(1.0, offset / max(sensor.min_range, 0.05)))
            toward_cable = (
                cos_to_payload
                >= np.cos(np.minimum(np.arccos(cos_limit) + cable_angle, np.pi))[:, None]
            )
            if toward_cable.any():
                keep(
                    _where(toward_cable, _cable_hits(o, d, trajectory, scene, toward_cable)),
                    HIT_CABLE,
                )
    if noise is None:
        noise = rng.normal(0.0, sensor.range_noise, best.shape)
    distance = best + noise
    valid = np.isfinite(best) & (distance >= sensor.min_range) & (distance <= sensor.max_range)
    points = distance[valid][:, None] * pattern.direction[valid]
    hits = kind[valid]
    intensity = np.array(
        [0.0, INTENSITY[HIT_GROUND], INTENSITY[HIT_BOX], INTENSITY[HIT_CABLE]], dtype=np.float32
    )
    return Scan(
        points.astype(np.float32),
        intensity[hits],
        np.broadcast_to(pattern.ring, best.shape)[valid],
        pattern.time[valid].astype(np.float32),
        hits,
    )


def _where(mask: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Return a (C, 16) array holding ``values`` at ``mask`` and inf elsewhere."""
    out = np.full(mask.shape, np.inf)
    out[mask] = values
    return out


def _box_hits(o, d, traj: ScanTrajectory, scene: SceneConfig, mask: np.ndarray) -> np.ndarray:
    """Return the entry distance of ``mask``ed rays into the box (slab method, box frame)."""
    column = np.nonzero(mask)[0]
    rot = box_rotations(traj.drone_position, traj.payload_position)[column]  # (K, 3, 3) box → map
    half = 0.5 * np.asarray(scene.box_size)
    ob = np.einsum("kji,kj->ki", rot, o[column, 0, :] - traj.payload_position[column])
    db = np.einsum("kji,kj->ki", rot, d[mask])
    t1 = (-half - ob) / db
    t2 = (half - ob) / db
    t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
    return np.where((t_far >= t_near) & (t_near > 0.0), t_near, np.inf)


def _cable_hits(o, d, traj: ScanTrajectory, scene: SceneConfig, mask: np.ndarray) -> np.ndarray:
    """Entry distance of the ``mask``ed rays into the cable cylinder (drone to the top of the box).

    A ray that starts inside the cylinder (a sensor on the cable's axis) cannot see it.
    """
    column = np.nonzero(mask)[0]
    rot = box_rotations(traj.drone_position, traj.payload_position)[column]
    top = traj.payload_position[column] + rot[:, :, 2] * (0.5 * scene.box_size[2])
    axis = traj.drone_position[column] - top
    length = np.linalg.norm(axis, axis=1)
    u = axis / length[:, None]  # (K, 3)
    w = o[column, 0, :] - top  # (K, 3)
    d = d[mask]
    d_perp = d - np.sum(d * u, axis=-1, keepdims=True) * u
    w_perp = w - np.sum(w * u, axis=-1, keepdims=True) * u
    a = np.sum(d_perp * d_perp, axis=-1)
    b = 2.0 * np.sum(d_perp * w_perp, axis=-1)
    c = np.sum(w_perp * w_perp, axis=-1) - scene.cable_radius**2
    disc = b * b - 4.0 * a * c
    t = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    along = np.sum((w + t[..., None] * d) * u, axis=-1)
    ok = (disc >= 0.0) & (c > 0.0) & (t > 0.0) & (along >= 0.0) & (along <= length)
    return np.where(ok, t, np.inf)


def interpolate_trajectory(
    stamps: np.ndarray,
    drone: np.ndarray,
    quaternions: np.ndarray,
    payload: np.ndarray,
    times: np.ndarray,
) -> ScanTrajectory:
    """Linear interpolation of positions and normalized-linear of quaternions at ``times``."""

    def lerp(values):
        return np.stack(
            [np.interp(times, stamps, values[:, i]) for i in range(values.shape[1])], axis=1
        )

    q = lerp(quaternions)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return ScanTrajectory(lerp(drone), rotation_matrices(q), lerp(payload))


def lidar_to_base(points: np.ndarray, mount_offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Points (N, 3) from lidar_link to base_link."""
    return points @ R_BASE_LIDAR.T + np.asarray(mount_offset)


def elevation_deg_of(base_point: np.ndarray, mount_offset=(0.0, 0.0, 0.0)) -> float:
    """Beam elevation [deg] at which a base_link point is seen (|ω| ≤ 15° is inside the fan)."""
    p = (np.asarray(base_point) - np.asarray(mount_offset)) @ R_BASE_LIDAR
    return math.degrees(math.atan2(p[2], math.hypot(p[0], p[1])))
