"""An animation of a run (GIF, matplotlib): side and top view, at sim time. ROS-free.

Each frame shows the drone, the cable and the payload box (truth, ``/slung/state``), the latest
LiDAR scan's returns placed in ``map`` with the drone's pose at each point's firing time (the
mount of ``slung_model.frames``), the setpoint, and the EKF's payload estimate with its 1σ
ellipse (the projection of the covariance of ``payload_relative_covariance``). The sim time is
on screen; a frame every ``FRAME_PERIOD_S`` of sim time, played at real time.
"""

from __future__ import annotations

import pathlib

import numpy as np

from slung_analysis.core.series import RunSeries, stamp_seconds
from slung_bringup.core.bagio import typestore
from slung_estimation.core.measurements import payload_relative_covariance
from slung_lidar.core import cloud as cloud_format
from slung_model.frames import R_BASE_LIDAR
from slung_model.rotations import rotation_matrices

FRAME_PERIOD_S = 0.2
MAX_POINTS = 1500  # returns drawn per scan (an even subsample)
CLOUD_TOPIC = "/slung/lidar/points"


def _clouds(bag: pathlib.Path):
    """Yield the bag's decoded point clouds (none from a bag that cannot be read whole)."""
    from rosbags.rosbag2 import Reader

    store = typestore()
    try:
        with Reader(bag) as reader:
            clouds = [c for c in reader.connections if c.topic == CLOUD_TOPIC]
            for connection, _, raw in reader.messages(connections=clouds):
                yield store.deserialize_cdr(raw, connection.msgtype)
    except Exception:  # noqa: BLE001 - a damaged bag: the animation goes without returns
        return


def scans_in_map(bag: pathlib.Path, series: RunSeries) -> list[tuple[float, np.ndarray]]:
    """Return (scan stamp [s], returns in ``map`` (N × 3)) of every cloud in the bag."""
    if len(series.t) == 0:
        return []
    rng = np.random.default_rng(0)
    out = []
    for msg in _clouds(bag):
        fields = [
            cloud_format.FieldSpec(f.name, f.offset, f.datatype, f.count) for f in msg.fields
        ]
        try:
            points = cloud_format.unpack(
                msg.data.tobytes(), fields, msg.point_step, msg.width, msg.height
            )
        except cloud_format.CloudFormatError:
            continue
        if len(points) > MAX_POINTS:
            points = points[np.sort(rng.choice(len(points), MAX_POINTS, replace=False))]
        stamp = stamp_seconds(msg.header)
        times = stamp + (points["time"] if "time" in points.dtype.names else 0.0)
        index = np.clip(np.searchsorted(series.t, times), 0, len(series.t) - 1)
        xyz = np.stack([points["x"], points["y"], points["z"]], axis=1).astype(float)
        in_base = xyz @ R_BASE_LIDAR.T
        R = rotation_matrices(series.quaternion[index])
        out.append((stamp, np.einsum("nij,nj->ni", R, in_base) + series.drone[index]))
    return out


def _ellipse(ax, mean2, cov2, **style):
    from matplotlib.patches import Ellipse

    variances, axes = np.linalg.eigh(cov2)
    angle = np.degrees(np.arctan2(axes[1, 1], axes[0, 1]))
    width, height = 2 * np.sqrt(np.maximum(variances[::-1], 0.0))
    patch = Ellipse(mean2, width, height, angle=angle, **style)
    ax.add_patch(patch)
    return patch


def _estimate_at(series: RunSeries, t: float, cable_length: float):
    """Return (payload position, its 3×3 covariance) of the last estimate at or before ``t``."""
    e = series.estimates
    i = int(np.searchsorted(e.t, t, side="right")) - 1
    if i < 0:
        return None
    relative, cov = payload_relative_covariance(e.x[i], e.P[i], cable_length, absolute=True)
    return e.x[i][0:3] + relative, cov


def animate_run(bag: pathlib.Path, series: RunSeries, path: pathlib.Path, title: str) -> bool:
    """Write the run's animation to ``path`` (GIF); False if the bag has no states."""
    if len(series.t) < 2:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scans = scans_in_map(bag, series)
    scan_t = np.array([s for s, _ in scans])
    box = np.asarray(series.plant_parameter("box_size"), dtype=float)
    ground = float(series.plant_parameter("ground_height"))
    cable_length = float(
        series.configuration.get("nodes", {})
        .get("ekf", {})
        .get("cable_length", series.plant_parameter("cable_length"))
    )
    both = np.vstack([series.drone, series.payload])
    low, high = both.min(axis=0) - 0.4, both.max(axis=0) + 0.4
    low[2] = min(low[2], ground - 0.1)
    fig, (side, top) = plt.subplots(1, 2, figsize=(9, 4.2), dpi=80)
    views = ((side, (0, 2), "x [m]", "z [m] (up)"), (top, (0, 1), "x [m]", "y [m]"))
    artists = []
    for ax, (i, j), xlabel, ylabel in views:
        ax.set_xlim(low[i], high[i])
        ax.set_ylim(low[j], high[j])
        ax.set_aspect("equal")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if j == 2:
            ax.axhline(ground, color="saddlebrown", lw=2)
        returns = ax.scatter([], [], s=2, c="tab:purple", alpha=0.5, label="LiDAR returns")
        (cable,) = ax.plot([], [], color="0.4", lw=1)
        (drone,) = ax.plot([], [], "k^", ms=9, label="drone")
        (payload,) = ax.plot([], [], "s", color="tab:orange", ms=8, label="payload (truth)")
        (setpoint,) = ax.plot([], [], "g+", ms=10, label="setpoint")
        (estimate,) = ax.plot([], [], ".", color="tab:blue", label="estimate ±1σ")
        artists.append((ax, (i, j), returns, cable, drone, payload, setpoint, estimate))
    side.legend(loc="lower center", bbox_to_anchor=(1.1, -0.32), ncol=5, fontsize=7)
    fig.subplots_adjust(bottom=0.22)
    clock = fig.suptitle("")
    ellipses: list = []
    frames = np.arange(series.t[0], series.t[-1] + 1e-9, FRAME_PERIOD_S)

    def draw(t: float):
        k = min(int(np.searchsorted(series.t, t)), len(series.t) - 1)
        d, p = series.drone[k], series.payload[k]
        s = int(np.searchsorted(scan_t, t, side="right")) - 1
        points = scans[s][1] if s >= 0 else np.zeros((0, 3))
        sp = [v for ts, v in series.setpoints if ts <= t]
        est = _estimate_at(series, t, cable_length)
        for patch in ellipses:
            patch.remove()
        ellipses.clear()
        for ax, (i, j), returns, cable, drone, payload, setpoint, estimate in artists:
            returns.set_offsets(points[:, [i, j]])
            cable.set_data([d[i], p[i]], [d[j], p[j]])
            drone.set_data([d[i]], [d[j]])
            payload.set_data([p[i]], [p[j]])
            setpoint.set_data(([sp[-1][i]], [sp[-1][j]]) if sp else ([], []))
            if est is None:
                estimate.set_data([], [])
                continue
            mean, cov = est
            estimate.set_data([mean[i]], [mean[j]])
            ellipses.append(
                _ellipse(ax, mean[[i, j]], cov[np.ix_([i, j], [i, j])], fc="tab:blue", alpha=0.3)
            )
        clock.set_text(f"{title} — t = {t:5.1f} s sim (box {box[0]:.2f} m)")
        return [*moving, *ellipses]

    moving = [a for group in artists for a in group[2:]] + [clock]
    _save_blitted(fig, moving, draw, frames, path)
    plt.close(fig)
    return True


def _save_blitted(fig, moving: list, draw, frames, path: pathlib.Path) -> None:
    """Write the GIF of ``draw(t)`` over ``frames``, the figure's still parts drawn once.

    Each frame restores the still background (axes, ticks, legend, ground) and draws only what
    moves (``draw`` returns those artists), as matplotlib's blitting does on screen; the frames
    are the canvas's pixels, quantized and joined by Pillow at real time.
    """
    from PIL import Image

    for artist in moving:
        artist.set_animated(True)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    size = fig.canvas.get_width_height()
    images = []
    for t in frames:
        fig.canvas.restore_region(background)
        for artist in draw(t):
            artist.set_animated(True)
            (artist.axes or fig).draw_artist(artist)
        rgb = Image.frombuffer("RGBA", size, bytes(fig.canvas.buffer_rgba())).convert("RGB")
        # a GIF frame has 256 colours: the fast octree finds them in 3 ms a frame, Pillow's
        # default median cut in 17 ms (a plot's few flat colours come out the same)
        images.append(rgb.quantize(method=Image.Quantize.FASTOCTREE))
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=int(round(1000 * FRAME_PERIOD_S)),
        loop=0,
    )
