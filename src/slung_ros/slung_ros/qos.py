"""QoS profiles of the slung graph, chosen per kind of stream."""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

#: Lockstep streams: nothing may be dropped, so reliable with a queue deep enough for a reader
#: in another process (the recorder, the EKF) to fall 10 s of a 1 kHz stream behind: a reliable
#: KEEP_LAST writer drops its oldest unacknowledged sample when its history is full (seen with
#: depth 200: a busy sensing process lost 13 % of the IMU samples of a 30 s run).
LOCKSTEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Subscribers that must see every sample of a 1 kHz stream even when they fall behind for a while
#: (the EKF's inputs, the recorder): 10 s of history before anything is lost.
DEEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Latest-value streams (setpoints, status) where a late joiner wants the last sample.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: /tf: tf2_ros's ``DynamicBroadcasterQoS`` (reliable, volatile, depth 100); /tf_static takes
#: ``LATCHED_QOS``, tf2_ros's ``StaticBroadcasterQoS``. In lockstep /tf takes the graph's deep
#: history instead, so that a recorder in another process falling behind loses nothing.
TF_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: /clock: reliable publisher, compatible with rclpy's best-effort time-source subscription.
CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
)
DIAGNOSTICS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
)


def stream_qos(lockstep: bool) -> QoSProfile:
    """Return a sensor stream's QoS: reliable in lockstep, sensor-data when free-running."""
    return LOCKSTEP_QOS if lockstep else qos_profile_sensor_data


#: The active setpoint, published as each waypoint comes due: reliable and latched, so that a late
#: joiner gets the one that holds (and those just before it).
SETPOINT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: The whole schedule as one ``nav_msgs/Path``, latched: one message however long the survey, so
#: that no DDS history bounds it (Fast DDS hands a late joiner at most 5000 samples of a topic).
PLAN_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
