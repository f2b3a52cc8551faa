"""PointCloud2 in, PayloadDetection out: one conversion for the tracker node and the replay."""

from __future__ import annotations

from sensor_msgs.msg import PointCloud2

from slung_model.frames import BASE_FRAME
from slung_msgs.msg import PayloadDetection
from slung_ros.stamps import from_time_msg, to_time_msg

from .core import cloud
from .core.tracker import STATUS_MALFORMED, Detection, PayloadTracker


def detect(tracker: PayloadTracker, msg: PointCloud2) -> tuple[int, Detection, bool]:
    """Return (scan stamp [ns], detection, malformed) of one cloud run through ``tracker``."""
    fields = [cloud.FieldSpec(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
    stamp_ns = from_time_msg(msg.header.stamp)
    try:
        points = cloud.unpack(
            bytes(msg.data), fields, msg.point_step, msg.width, msg.height, msg.is_bigendian
        )
    except cloud.CloudFormatError as exc:
        return stamp_ns, Detection(False, STATUS_MALFORMED, str(exc)), True
    return stamp_ns, tracker.process(points), False


def detection_message(scan_ns: int, d: Detection) -> PayloadDetection:
    """Return the PayloadDetection of ``d``, stamped at the payload returns' mean firing time."""
    out = PayloadDetection(
        valid=d.valid,
        status=d.status,
        detail=d.detail,
        num_points=d.num_points,
        num_clusters=d.num_clusters,
    )
    out.header.stamp = to_time_msg(scan_ns + int(round(d.time_offset * 1e9)))
    out.scan_start = to_time_msg(scan_ns)
    out.header.frame_id = BASE_FRAME
    if d.valid:
        out.centroid.x, out.centroid.y, out.centroid.z = (float(v) for v in d.centroid)
        out.covariance = d.covariance.ravel().tolist()
    ground = d.ground
    if ground is not None and ground.valid:
        out.ground_valid = True
        out.ground_point.x, out.ground_point.y, out.ground_point.z = (
            float(v) for v in ground.point
        )
        out.ground_normal.x, out.ground_normal.y, out.ground_normal.z = (
            float(v) for v in ground.normal
        )
        out.ground_sigma = ground.sigma
        out.ground_points = ground.points
    return out
