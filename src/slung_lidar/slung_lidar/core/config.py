"""Parameters of the VLP-16 and of the tracker, and the factories of their core objects, ROS-free.

The nodes declare these tables; offline tools resolve them (``slung_model.parameters``) and
call the same factories.
"""

from __future__ import annotations

from typing import Any

from slung_model.frames import LIDAR_MOUNT_OFFSET
from slung_model.parameters import ParameterRangeError, ParamSpec, physical
from slung_model.terrain import TERRAIN_PARAMETERS, terrain_from_parameters

from .ground import GroundFitConfig
from .tracker import PayloadTracker, TrackerConfig
from .vlp16 import SceneConfig, Vlp16Config

#: lockstep runs: the first messages wait for the stream's readers (``slung_ros.held``)
WAIT_FOR_READERS = ParamSpec(
    "wait_for_subscribers",
    0,
    "lockstep: hold the first messages until this many readers have matched (the run's "
    "recorder, the next node; at most 5 s); 0: no wait",
    0,
    100,
)

VLP16_PARAMETERS = (
    *physical("rpm"),
    ParamSpec("range_noise", 0.015, "range noise 1 sigma [m]", 0.0, 1.0),
    ParamSpec("min_range", 0.5, "blind zone: no return closer than this [m]", 0.0, 10.0),
    ParamSpec("max_range", 100.0, "maximum range [m]", 1.0, 200.0),
    ParamSpec(
        "mount_offset", list(LIDAR_MOUNT_OFFSET), "lidar origin in base_link [m]", -1.0, 1.0, 3
    ),
    *physical("box_size"),
    ParamSpec("cable_radius", 0.003, "cable radius [m]", 0.0, 0.1),
    *physical(*TERRAIN_PARAMETERS),
    ParamSpec(
        "blackout",
        [0.0, 0.0],
        "sim-time windows without any return, flat list start end [s] per window (a LiDAR "
        "dropout: the scans still come, empty); [0, 0]: none",
        0.0,
        1e6,
    ),
    ParamSpec("seed", 1, "seed of the range noise", 0, 2**31 - 1),
    ParamSpec("lockstep", True, "reliable, deep queues (lockstep) instead of sensor-data QoS"),
    WAIT_FOR_READERS,
)


def build_sensor(p: dict[str, Any]) -> tuple[Vlp16Config, SceneConfig]:
    """Return the sensor and the scene it sees from ``VLP16_PARAMETERS`` values."""
    sensor = Vlp16Config(
        p["rpm"], p["range_noise"], p["min_range"], p["max_range"], tuple(p["mount_offset"])
    )
    terrain = terrain_from_parameters(p)
    scene = SceneConfig(tuple(p["box_size"]), p["cable_radius"], terrain.height, terrain)
    try:
        sensor.validate()
        scene.validate()
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc
    return sensor, scene


TRACKER_PARAMETERS = (
    *physical("cable_length"),
    *physical("box_size"),
    ParamSpec("min_points", 10, "fewest payload returns for a valid detection", 3, 100000),
    ParamSpec("clusters", 2, "k of k-means (>= 2)", 2, 10),
    ParamSpec(
        "ground_margin",
        0.1,
        "with a mounting offset: returns beyond L + offset + half diagonal + this are ground [m]",
        0.0,
        10.0,
    ),
    ParamSpec(
        "cable_margin", 0.05, "returns nearer than the top face less this are cable [m]", 0.0, 10.0
    ),
    ParamSpec(
        "surface_bias_correction",
        True,
        "move the centroid of the seen top face back to the box centre",
    ),
    ParamSpec(
        "mount_offset", list(LIDAR_MOUNT_OFFSET), "lidar origin in base_link [m]", -1.0, 1.0, 3
    ),
    ParamSpec("min_range", 0.5, "the sensor's blind zone [m]", 0.0, 10.0),
    ParamSpec("range_noise", 0.015, "the sensor's range noise 1 sigma [m]", 0.0, 1.0),
    *physical("rpm"),
    ParamSpec(
        "ground_fit", True, "fit the ground below the payload to the other returns (the altimeter)"
    ),
    ParamSpec(
        "ground_radius",
        GroundFitConfig.radius,
        "returns within this of the payload's vertical make the ground fit [m]",
        0.1,
        10.0,
    ),
    ParamSpec("seed", 2, "seed of k-means' initialization", 0, 2**31 - 1),
    ParamSpec("lockstep", True, "reliable, deep queues (lockstep) instead of sensor-data QoS"),
    WAIT_FOR_READERS,
)


def build_tracker(p: dict[str, Any]) -> PayloadTracker:
    """Return the payload tracker of ``TRACKER_PARAMETERS`` values."""
    config = TrackerConfig(
        p["cable_length"],
        tuple(p["box_size"]),
        p["min_points"],
        p["clusters"],
        p["ground_margin"],
        p["cable_margin"],
        p["surface_bias_correction"],
        tuple(p["mount_offset"]),
        p["min_range"],
        p["range_noise"],
        p["rpm"],
        p["seed"],
        GroundFitConfig(radius=p["ground_radius"], range_noise=p["range_noise"])
        if p["ground_fit"]
        else None,
    )
    try:
        return PayloadTracker(config)
    except ValueError as exc:
        raise ParameterRangeError(str(exc)) from exc
