"""tf on the live graph: ``/tf`` and ``/tf_static`` as tf2_ros publishes them.

``TransformPublisher`` sends ``slung_model.frames.Transform`` values as ``tf2_msgs/TFMessage``
on ``/tf`` (tf2_ros's ``TransformBroadcaster``: reliable, volatile); ``publish_static`` latches
fixed ones on ``/tf_static`` (``StaticTransformBroadcaster``: reliable, transient local, so a
late listener still gets them). The topics are absolute, as tf2's are; a multi-vehicle graph remaps
them. Where the ROS install lacks geometry2 (the PyPI wheels), the workspace's own ``tf2_msgs``
package provides the message.
"""

from __future__ import annotations

from typing import Iterable

from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile

from slung_model.frames import Transform
from tf2_msgs.msg import TFMessage

from .qos import LATCHED_QOS, TF_QOS
from .stamps import to_time_msg

TF_TOPIC, TF_STATIC_TOPIC = "/tf", "/tf_static"


def transform_stamped(t: Transform) -> TransformStamped:
    """Return the ``geometry_msgs/TransformStamped`` of ``t``."""
    msg = TransformStamped()
    msg.header.stamp = to_time_msg(t.stamp_ns)
    msg.header.frame_id = t.parent
    msg.child_frame_id = t.child
    tr, q = msg.transform.translation, msg.transform.rotation
    tr.x, tr.y, tr.z = t.translation
    q.w, q.x, q.y, q.z = t.rotation
    return msg


class TransformPublisher:
    """A node's ``/tf``: ``send`` publishes moving transforms (tf2_ros's TransformBroadcaster)."""

    def __init__(self, node: Node, qos: QoSProfile = TF_QOS) -> None:
        self._pub = node.create_publisher(TFMessage, TF_TOPIC, qos)

    def send(self, transforms: Iterable[Transform]) -> None:
        """Publish ``transforms`` on ``/tf`` in one message."""
        self._pub.publish(TFMessage(transforms=[transform_stamped(t) for t in transforms]))


def publish_static(node: Node, transforms: Iterable[Transform]):
    """Latch ``transforms`` on ``/tf_static`` (tf2_ros's StaticTransformBroadcaster).

    Returns the publisher, which must live as long as the node for late listeners to get them.
    """
    pub = node.create_publisher(TFMessage, TF_STATIC_TOPIC, LATCHED_QOS)
    pub.publish(TFMessage(transforms=[transform_stamped(t) for t in transforms]))
    return pub
