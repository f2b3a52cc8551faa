"""The topics of the node graph (docs/architecture.md) and how each is recorded, ROS-free."""

from __future__ import annotations

from dataclasses import dataclass

from slung_bringup.core.bagio import QosSpec


@dataclass(frozen=True)
class TopicSpec:
    """A recorded topic: name (relative: follows the namespace), type, the QoS offered."""

    name: str
    msgtype: str
    qos: QosSpec = QosSpec(depth=200)


#: What the recorder takes by default. /clock is left out: every message carries the sim time it
#: was valid at, `slung bag play` (and `ros2 bag play --clock`) regenerate the clock, and
#: recording its 1 kHz stream costs the lockstep graph a tenth of its speed.
GRAPH_TOPICS = (
    TopicSpec("slung/state", "slung_msgs/msg/SlungState"),
    TopicSpec("slung/mocap/pose", "geometry_msgs/msg/PoseStamped"),
    TopicSpec("slung/gnss/fix", "sensor_msgs/msg/NavSatFix"),
    TopicSpec("slung/imu", "sensor_msgs/msg/Imu"),
    TopicSpec(
        "slung/setpoint",
        "geometry_msgs/msg/PoseStamped",
        QosSpec(transient_local=True, depth=100),
    ),
    TopicSpec("slung/plan", "nav_msgs/msg/Path", QosSpec(transient_local=True, depth=1)),
    TopicSpec("slung/wrench_cmd", "geometry_msgs/msg/WrenchStamped"),
    TopicSpec("slung/motor_cmd", "slung_msgs/msg/MotorCommand"),
    TopicSpec("slung/controller/status", "slung_msgs/msg/ControllerStatus"),
    TopicSpec("slung/lidar/points", "sensor_msgs/msg/PointCloud2", QosSpec(depth=20)),
    TopicSpec("slung/payload/detection", "slung_msgs/msg/PayloadDetection"),
    TopicSpec("slung/estimate", "slung_msgs/msg/SlungEstimate"),
    TopicSpec("slung/payload/relative", "geometry_msgs/msg/PointStamped"),
    TopicSpec("slung/odometry", "nav_msgs/msg/Odometry"),
    TopicSpec("slung/ground", "slung_msgs/msg/GroundEstimate"),
    TopicSpec("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", QosSpec(depth=10)),
    TopicSpec("/tf", "tf2_msgs/msg/TFMessage", QosSpec(depth=100)),
    TopicSpec("/tf_static", "tf2_msgs/msg/TFMessage", QosSpec(transient_local=True, depth=1)),
)


def import_message_class(msgtype: str):
    """Return the Python message class of ``pkg/msg/Type`` (rosidl layout ``pkg.msg.Type``)."""
    import importlib

    parts = msgtype.split("/")
    if len(parts) != 3:
        raise ValueError(f"message type must read 'pkg/msg/Type', got '{msgtype}'")
    module = importlib.import_module(f"{parts[0]}.{parts[1]}")
    return getattr(module, parts[2])


#: Where a bag keeps its run's configuration (``configuration.py``): metadata.yaml's
#: ``custom_data`` key and a latched topic.
CUSTOM_DATA_KEY = "slung_configuration"
PARAMETERS_TOPIC = "/slung/parameters"
PARAMETERS_TYPE = "std_msgs/msg/String"
