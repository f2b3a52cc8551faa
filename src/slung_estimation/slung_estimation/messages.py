"""Estimates as ``slung_msgs/SlungEstimate``: one conversion for the node and the replay."""

from __future__ import annotations

from slung_model.frames import MAP_FRAME
from slung_msgs.msg import SlungEstimate
from slung_ros.stamps import to_time_msg

from .core.estimator import Estimate, payload_relative


def estimate_message(e: Estimate, est) -> SlungEstimate:
    """SlungEstimate of one processed estimate (its counters as they stood after its update)."""
    msg = SlungEstimate()
    msg.header.stamp = to_time_msg(e.stamp_ns)
    msg.header.frame_id = MAP_FRAME
    msg.state = e.x[:10].tolist()  # the 10 states of eq. 4.28 (an augmented filter has more)
    msg.covariance = e.P[:10, :10].ravel().tolist()
    rel, rel_cov = payload_relative(e, est.config.params.cable_length)
    c = {"pose_accepted": 0, "pose_rejected": 0, **(e.counters or est.counters)}
    msg.payload_relative.x, msg.payload_relative.y, msg.payload_relative.z = rel.tolist()
    msg.payload_relative_covariance = rel_cov.ravel().tolist()
    msg.nis = float(e.nis)
    msg.pose_updates_accepted, msg.pose_updates_rejected = c["pose_accepted"], c["pose_rejected"]
    msg.payload_updates_accepted, msg.payload_updates_rejected = (
        c["payload_accepted"],
        c["payload_rejected"],
    )
    msg.late_measurements, msg.resets = c["late"], c["resets"]
    msg.cable_model = e.cable
    msg.model_errors = c.get("model_errors", 0)
    return msg
