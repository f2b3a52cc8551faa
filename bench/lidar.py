#!/usr/bin/env python3
"""Benchmark (not a test): the VLP-16 ray caster and the tracker.

The caster, the tracker, its clustering step against scikit-learn's KMeans on the same points, and
the cost of building + publishing a scan.

Run: ``make bench`` (installs scikit-learn) or ``source tools/env.sh && python bench/lidar.py``.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.cluster.vq import kmeans2
from timing import best_of

from slung_lidar.core import cloud, vlp16
from slung_lidar.core.tracker import PayloadTracker, TrackerConfig
from slung_lidar.testing import PATTERN, as_cloud, hanging, static_trajectory


def main() -> None:
    rng = np.random.default_rng(0)
    drone, payload = hanging(2.6, 1.71, (0.0, 0.4))
    traj = static_trajectory(drone, payload)
    sensor, scene = vlp16.Vlp16Config(), vlp16.SceneConfig()
    t_cast = best_of(lambda: vlp16.cast(PATTERN, traj, sensor, scene, rng), number=20)
    scan = vlp16.cast(PATTERN, traj, sensor, scene, rng)
    points = as_cloud(scan)
    tracker = PayloadTracker(TrackerConfig(cable_length=1.71))
    t_track = best_of(lambda: tracker.process(points), number=20)
    near, far = tracker.range_window()
    rng_l = np.linalg.norm(scan.points, axis=1)
    gated = (scan.points[(rng_l >= near) & (rng_l <= far)]).astype(float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_kmeans2 = best_of(
            lambda: kmeans2(gated, 2, minit="++", seed=np.random.default_rng(1)), number=50
        )
    print("| what | per call |\n|---|---|")
    print(
        f"| cast one revolution ({PATTERN.direction.shape[0] * 16} rays, {len(scan.points)} "
        f"returns) | {t_cast * 1e3:.2f} ms |"
    )
    print(
        f"| tracker on that scan ({len(gated)} points in the range window) | {t_track * 1e3:.2f} "
        "ms |"
    )
    print(f"| scipy kmeans2, k=2, ++ init | {t_kmeans2 * 1e3:.3f} ms |")
    try:
        from sklearn.cluster import KMeans

        km = KMeans(n_clusters=2, n_init=1, init="k-means++", random_state=1)
        t_sklearn = best_of(lambda: km.fit(gated), number=20)
        print(f"| scikit-learn KMeans, k=2, ++ init, n_init=1 | {t_sklearn * 1e3:.3f} ms |")
        print(f"| ratio scikit-learn / kmeans2 | {t_sklearn / t_kmeans2:.1f}x |")
    except ImportError:
        print("| scikit-learn KMeans | not installed (make bench installs it) |")
    t_pack = best_of(
        lambda: cloud.pack(scan.points, scan.intensity, scan.ring, scan.time), number=50
    )
    print(f"| pack {len(scan.points)} points into one buffer | {t_pack * 1e3:.2f} ms |")
    try:
        import rclpy
        from rclpy.context import Context
        from sensor_msgs.msg import PointCloud2, PointField

        ctx = Context()
        rclpy.init(context=ctx, domain_id=91)
        node = rclpy.create_node("bench_lidar", context=ctx)
        pub = node.create_publisher(PointCloud2, "points", 10)
        fields = [PointField(name=n, offset=o, datatype=d, count=1) for n, o, d in cloud.FIELDS]

        def publish():
            data = cloud.pack(scan.points, scan.intensity, scan.ring, scan.time)
            pub.publish(
                PointCloud2(
                    height=1,
                    width=len(scan.points),
                    fields=fields,
                    point_step=22,
                    row_step=len(data),
                    data=data,
                    is_dense=True,
                )
            )

        t_pub = best_of(publish, number=20)
        print(
            f"| build + publish the PointCloud2 ({len(scan.points) * 22 / 1024:.0f} KiB, no "
            f"subscriber) | {t_pub * 1e3:.2f} ms |"
        )
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    except ImportError:
        pass


if __name__ == "__main__":
    main()
