"""tf on the live graph: a listener composes /tf_static and /tf and finds the payload in the scans.

The plant publishes the true ``map → base_link`` and ``map → payload`` on ``/tf``, the VLP-16 its
mount ``base_link → lidar_link`` on ``/tf_static``. A subscriber that knows nothing else (no
code of the nodes) composes the two and must place the LiDAR's payload returns on the top face
of the payload it is told about, scan after scan, while the payload swings.
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import PointCloud2

from slung_lidar.nodes.vlp16 import Vlp16Node
from slung_model.parameters import default
from slung_msgs.msg import MotorCommand
from slung_ros.stamps import to_time_msg
from slung_ros.testing import RosHarness
from slung_sim.nodes.plant import PlantNode
from tf2_msgs.msg import TFMessage

BOX_HEIGHT = default("box_size")[2]
HOVER = (
    (default("drone_mass") + default("payload_mass")) * default("gravity") / (4 * default("kf"))
)


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _quat(rotation) -> tuple:
    return (rotation.x, rotation.y, rotation.z, rotation.w)


@pytest.fixture
def received():
    ros = RosHarness()
    plant = PlantNode(
        context=ros.context,
        parameter_overrides=[
            Parameter("lockstep", value=False),
            Parameter("duration", value=0.0),
            Parameter("initial_drone_position", value=[0.0, 0.0, 1.6]),
            Parameter("initial_payload_offset", value=[0.0, 0.3]),  # it swings across the fan
        ],
    )
    vlp16 = Vlp16Node(
        context=ros.context, parameter_overrides=[Parameter("lockstep", value=False)]
    )
    got = {"static": [], "tf": [], "clouds": []}
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    ros.probe.create_subscription(TFMessage, "/tf_static", got["static"].append, latched)
    ros.probe.create_subscription(TFMessage, "/tf", got["tf"].append, 100)
    ros.probe.create_subscription(
        PointCloud2, "/slung/lidar/points", got["clouds"].append, qos_profile_sensor_data
    )
    command = ros.probe.create_publisher(MotorCommand, "/slung/motor_cmd", 10)
    hover = MotorCommand(throttle=[HOVER] * 4)
    hover.header.stamp = to_time_msg(3_600_000_000_000)  # never stale: a level hover throughout
    ros.probe.create_timer(0.005, lambda: command.publish(hover))
    ros.add(vlp16)
    ros.add(plant)
    assert ros.spin_until(lambda: len(got["clouds"]) >= 12, 30.0)
    ros.close()
    return got


def test_composing_live_tf_puts_the_payload_returns_on_the_payloads_top_face(received):
    [static] = received["static"]
    [mount] = [t for t in static.transforms if t.child_frame_id == "lidar_link"]
    assert mount.header.frame_id == "base_link"
    base, payload = [], {}
    for message in received["tf"]:
        for t in message.transforms:
            assert t.header.frame_id == "map"
            tr = t.transform.translation
            if t.child_frame_id == "base_link":
                base.append((_ns(t.header.stamp), (tr.x, tr.y, tr.z), _quat(t.transform.rotation)))
            elif t.child_frame_id == "payload":
                payload[_ns(t.header.stamp)] = np.array([tr.x, tr.y, tr.z])
    base.sort()
    stamps = np.array([b[0] for b in base])
    m = mount.transform
    mount_rotation = Rotation.from_quat(_quat(m.rotation))
    mount_offset = np.array([m.translation.x, m.translation.y, m.translation.z])
    checked, offsets = 0, []
    for cloud in received["clouds"][1:]:  # the first scan may start before the first tf
        assert cloud.header.frame_id == "lidar_link"
        offset = {f.name: f.offset for f in cloud.fields}
        records = np.frombuffer(
            bytes(cloud.data),
            dtype=np.dtype(
                {
                    "names": ["x", "y", "z", "t"],
                    "formats": ["<f4"] * 4,
                    "offsets": [offset[n] for n in ("x", "y", "z", "time")],
                    "itemsize": cloud.point_step,
                }
            ),
        )
        start = _ns(cloud.header.stamp)
        times = start + (records["t"].astype(float) * 1e9).astype(np.int64)
        in_base = mount_rotation.apply(np.stack([records[a] for a in "xyz"], axis=1))
        in_base += mount_offset
        nearest = np.clip(np.searchsorted(stamps, times), 0, len(base) - 1)
        in_map = np.empty_like(in_base)
        for k in np.unique(nearest):
            rows = nearest == k
            _, translation, rotation = base[k]
            in_map[rows] = Rotation.from_quat(rotation).apply(in_base[rows]) + translation
        hit = in_map[:, 2] > 0.05  # the ground's returns lie at z = 0
        above, seen_at = in_map[hit], times[hit].mean()  # the box is hit within milliseconds
        truth = payload[min(payload, key=lambda s: abs(s - seen_at))]
        assert len(above) > 20
        centroid = above.mean(axis=0)
        assert np.linalg.norm(centroid[:2] - truth[:2]) < 0.03  # horizontally within 3 cm
        assert abs(centroid[2] - (truth[2] + BOX_HEIGHT / 2)) < 0.03  # on the box's top face
        offsets.append(truth[1])
        checked += 1
    assert checked >= 10
    assert np.ptp(offsets) > 0.2  # the payload swung across the fan meanwhile
