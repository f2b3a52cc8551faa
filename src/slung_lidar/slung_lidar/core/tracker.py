"""Payload tracker on one VLP-16 scan (thesis §4.1.2), ROS-free.

1. Non-finite points are dropped (counted).
2. Range gating (the thesis drops z beyond L): the payload centre is one cable length L from the
   attachment point (the drone origin), so returns beyond the box (``range_window``) are ground
   and returns nearer than its top face less ``cable_margin`` are the cable footprint.
3. k-means (``scipy.cluster.vq.kmeans2``, k ≥ 2, seeded; default 4) splits what is left; the
   payload is the compact, populated cluster whose range is nearest L − h/2, the range of the top
   face (ground that reaches into the range window when the drone flies lower than L + margin lies
   farther and spreads wider than the box), together with every
   cluster whose mean lies within the box of it (k-means also splits a lone payload), trimmed to
   the box around their centroid; cable and noise returns fall in the clusters left out.
   A payload whose returns reach the outermost rings (±15°) with its centroid beyond
   ``FAN_EDGE_DEG`` sticks out of the beam fan: the part outside is not seen, its centroid would
   be biased toward the fan (by 5 cm at 16° on a 1 m cable), and it is rejected
   (``STATUS_OUT_OF_FAN``).
4. The centroid of the payload points lies on the faces the sensor sees. With the sensor at the
   cable attachment, that is the top face, h/2 nearer than the box centre along the cable; the
   ``surface_bias_correction`` moves the centroid back by h/2 along the line of sight (measured
   effect: see the tests and the pendulum_rig report).
5. The covariance comes from the beam geometry: ring quantization along the spin axis
   ((r·2°)²/12 per ring seen), azimuth quantization across, range noise over √N along the beam.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import warnings

import numpy as np
from scipy.cluster.vq import kmeans2

from .ground import GroundFitConfig, GroundObservation, fit_ground
from .vlp16 import FIRING_CYCLE_S, R_BASE_LIDAR, elevation_deg_of

STATUS_OK, STATUS_EMPTY, STATUS_MALFORMED, STATUS_NON_FINITE = 0, 1, 2, 3
STATUS_TOO_FEW, STATUS_OUT_OF_FAN, STATUS_BLIND_ZONE, STATUS_NO_CLUSTER = 4, 5, 6, 7
RING_SPACING_RAD = math.radians(2.0)


@dataclass(frozen=True)
class TrackerConfig:
    """Tracker parameters (lengths in m)."""

    cable_length: float = 1.0
    box_size: tuple[float, float, float] = (0.2, 0.2, 0.15)
    min_points: int = 10
    clusters: int = 2
    ground_margin: float = 0.1
    cable_margin: float = 0.05
    surface_bias_correction: bool = True
    mount_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    min_range: float = 0.5
    range_noise: float = 0.015
    rpm: float = 600.0
    seed: int = 0
    ground_fit: GroundFitConfig | None = None  # None: no ground estimate

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first out-of-range parameter."""
        if not self.cable_length > 0.0:
            raise ValueError(f"parameter 'cable_length' must be > 0, got {self.cable_length}")
        if self.clusters < 2:
            raise ValueError(
                "parameter 'clusters' must be >= 2 (cable/noise apart from the payload), got "
                f"{self.clusters}"
            )
        if self.min_points < 3:
            raise ValueError(f"parameter 'min_points' must be >= 3, got {self.min_points}")

    @property
    def half_diagonal(self) -> float:
        """Half the box's space diagonal [m]."""
        return 0.5 * math.sqrt(sum(s * s for s in self.box_size))


@dataclass
class Detection:
    """Result for one scan; ``centroid``, ``covariance`` in base_link, meaningful only if valid."""

    valid: bool
    status: int
    detail: str = ""
    centroid: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    covariance: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    num_points: int = 0
    num_clusters: int = 0
    time_offset: float = 0.0  # s from scan start: mean firing time of the payload points
    dropped_non_finite: int = 0
    ground: GroundObservation | None = None  # the ground below it (``ground.fit_ground``)


#: The outermost rings of the VLP-16 (the driver numbers rings by elevation: 0 is −15°, 15 is +15°)
EDGE_RINGS = (0, 15)
#: Elevation of the seen centroid [deg] beyond which a payload on an outermost ring is cut by
#: the fan's edge (a 1 m cable's box: the centroid 1.4 cm short of the truth at 14°, 5 cm at 16°)
FAN_EDGE_DEG = 13.0


def _at_fan_edge(rings: np.ndarray) -> bool:
    """Whether payload returns lie on an outermost ring: the box may stick out of the fan."""
    return bool(np.isin(rings, EDGE_RINGS).any())


class PayloadTracker:
    """Stateful only in its random generator and the last good elevation (names fan losses)."""

    def __init__(self, config: TrackerConfig):
        config.validate()
        self.config = config
        self.rng = np.random.default_rng(config.seed)
        self._last_elevation_deg: float | None = None

    def process(self, cloud: np.ndarray) -> Detection:
        """One scan (a structured array with x, y, z and optionally ring, time) → a detection."""
        c = self.config
        if len(cloud) == 0:
            return Detection(False, STATUS_EMPTY, "empty cloud")
        xyz = np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=1).astype(float)
        finite = np.all(np.isfinite(xyz), axis=1)
        dropped = int(np.count_nonzero(~finite))
        if not finite.any():
            return Detection(
                False,
                STATUS_NON_FINITE,
                f"all {dropped} points non-finite",
                dropped_non_finite=dropped,
            )
        xyz, sub = xyz[finite], cloud[finite]
        rng_lidar = np.linalg.norm(xyz, axis=1)
        detection = self._detect(xyz, sub, rng_lidar, dropped)
        if c.ground_fit is not None:
            detection.ground = self._ground(xyz, rng_lidar, detection)
        return detection

    def _ground(self, xyz: np.ndarray, ranges: np.ndarray, detection: Detection):
        """Fit the ground below the payload (below the drone if none) to the returns beyond it."""
        c = self.config
        beyond = xyz[ranges > self.range_window()[1]] @ R_BASE_LIDAR.T + np.asarray(c.mount_offset)
        if detection.valid:
            centre = detection.centroid
            bottom = float(centre[2]) - 0.5 * c.box_size[2]
        else:  # no payload found (resting, out of the fan): below the drone, whatever is there
            centre, bottom = np.zeros(3), 0.0
        return fit_ground(beyond, centre[:2], bottom, c.ground_fit)

    def _detect(
        self, xyz: np.ndarray, sub: np.ndarray, rng_lidar: np.ndarray, dropped: int
    ) -> Detection:
        """Return the payload's detection among the finite returns ``xyz`` (lidar_link)."""
        c = self.config
        near, far = self.range_window()
        keep = (rng_lidar >= near) & (rng_lidar <= far)
        if np.count_nonzero(keep) < c.min_points:
            return self._lost(int(np.count_nonzero(keep)), dropped)
        pts = xyz[keep] @ R_BASE_LIDAR.T + np.asarray(c.mount_offset)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "one of the clusters is empty" is fine here
            _, labels = kmeans2(pts, c.clusters, minit="++", seed=self.rng)
        payload, in_payload = self._payload_points(pts, labels)
        if len(payload) < c.min_points:
            return Detection(
                False,
                STATUS_NO_CLUSTER,
                f"largest cluster has {len(payload)} points",
                num_clusters=c.clusters,
                dropped_non_finite=dropped,
            )
        names = sub.dtype.names or ()
        elevation = elevation_deg_of(payload.mean(axis=0), c.mount_offset)
        if (
            "ring" in names
            and abs(elevation) > FAN_EDGE_DEG
            and _at_fan_edge(sub["ring"][keep][in_payload])
        ):
            self._last_elevation_deg = elevation
            return Detection(
                False,
                STATUS_OUT_OF_FAN,
                "payload reaches the outermost ring of the ±15° beam fan (at "
                f"{self._last_elevation_deg:.1f}°): part of it is not seen",
                num_points=len(payload),
                num_clusters=c.clusters,
                dropped_non_finite=dropped,
            )
        centroid = payload.mean(axis=0)
        line_of_sight = centroid / np.linalg.norm(centroid)
        if c.surface_bias_correction:
            centroid = centroid + 0.5 * c.box_size[2] * line_of_sight
        rings = len(np.unique(sub["ring"][keep][in_payload])) if "ring" in names else 1
        times = sub["time"][keep][in_payload] if "time" in names else np.zeros(1)
        self._last_elevation_deg = elevation_deg_of(centroid, c.mount_offset)
        return Detection(
            True,
            STATUS_OK,
            "",
            centroid,
            self._covariance(centroid, len(payload), rings),
            len(payload),
            c.clusters,
            float(np.mean(times)),
            dropped,
        )

    def range_window(self) -> tuple[float, float]:
        """Ranges [m] where payload returns can be (step 2 of the module docstring).

        A sensor at the cable attachment sees only the box's top face, L − h/2 away along the
        cable,
        so the window closes just past that face (ground under a low-flying drone stays out); a
        mounting offset exposes side faces, and the window then reaches L + half the diagonal.
        """
        c = self.config
        offset = float(np.linalg.norm(c.mount_offset))
        noise = 3.0 * c.range_noise
        face = c.cable_length - 0.5 * c.box_size[2]
        near = face - offset - noise - c.cable_margin
        if offset < 1e-6:
            far = (
                math.sqrt(face**2 + (0.5 * c.box_size[0]) ** 2 + (0.5 * c.box_size[1]) ** 2)
                + noise
                + c.cable_margin
            )
        else:
            far = c.cable_length + offset + c.half_diagonal + noise + c.ground_margin
        return near, far

    def _payload_points(
        self, pts: np.ndarray, labels: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the payload's points.

        Of the compact, populated clusters (ground reaching into the range window is spread far
        wider than the box) the one nearest the range of the top face, merged
        with the clusters whose means lie inside the box around it, trimmed to the box.
        """
        c = self.config
        counts = np.bincount(labels, minlength=c.clusters)
        means = np.array(
            [
                pts[labels == k].mean(axis=0) if counts[k] else np.full(3, np.inf)
                for k in range(c.clusters)
            ]
        )
        spread = np.array(
            [
                np.percentile(np.linalg.norm(pts[labels == k] - means[k], axis=1), 90)
                if counts[k]
                else np.inf
                for k in range(c.clusters)
            ]
        )
        # the seen top face lies L - h/2 from the attachment point; ground lies farther
        face_range = c.cable_length - 0.5 * c.box_size[2]
        mismatch = np.abs(
            np.linalg.norm(np.where(np.isfinite(means), means, 0.0), axis=1) - face_range
        )
        candidate = (
            (spread <= 1.5 * c.half_diagonal)
            & (counts >= max(3, c.min_points // 2))
            & (mismatch <= c.half_diagonal)
        )
        if not candidate.any():
            return pts[:0], np.zeros(len(pts), dtype=bool)
        seed = int(np.argmin(np.where(candidate, mismatch, np.inf)))
        members = np.linalg.norm(means - means[seed], axis=1) <= c.half_diagonal
        in_payload = members[labels]
        centre = pts[in_payload].mean(axis=0)
        in_payload &= np.linalg.norm(pts - centre, axis=1) <= 1.2 * c.half_diagonal
        return pts[in_payload], in_payload

    def _lost(self, points: int, dropped: int) -> Detection:
        c = self.config
        if c.cable_length + c.half_diagonal < c.min_range:
            return Detection(
                False,
                STATUS_BLIND_ZONE,
                f"payload at {c.cable_length} m is inside the {c.min_range} m blind zone",
                dropped_non_finite=dropped,
            )
        if (
            self._last_elevation_deg is not None
            and abs(self._last_elevation_deg) > FAN_EDGE_DEG - 3.0
        ):
            return Detection(
                False,
                STATUS_OUT_OF_FAN,
                f"payload left the ±15° beam fan (last seen at {self._last_elevation_deg:.1f}°)",
                dropped_non_finite=dropped,
            )
        return Detection(
            False,
            STATUS_TOO_FEW,
            f"{points} points near the cable length, need {c.min_points}",
            dropped_non_finite=dropped,
        )

    def _covariance(self, centroid: np.ndarray, n: int, rings: int) -> np.ndarray:
        """Beam-geometry covariance in base_link (module docstring, step 5)."""
        c = self.config
        r = float(np.linalg.norm(centroid))
        azimuth_step = c.rpm / 60.0 * 2.0 * math.pi * FIRING_CYCLE_S
        var_spin = (r * RING_SPACING_RAD) ** 2 / (12.0 * max(rings, 1))
        var_across = (r * azimuth_step) ** 2 / 12.0 + c.range_noise**2 / n
        var_along = (
            c.range_noise**2 / n + (0.01 * c.box_size[2]) ** 2
        )  # + the bias model (tilted box)
        los = centroid / r
        spin = np.array([1.0, 0.0, 0.0])
        spin = spin - (spin @ los) * los
        spin /= np.linalg.norm(spin)
        across = np.cross(los, spin)
        basis = np.stack([spin, across, los], axis=1)
        return basis @ np.diag([var_spin, var_across, var_along]) @ basis.T
