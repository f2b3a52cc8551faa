"""The figures of a run (thesis figs. 4.8-4.10, 4.21-4.24, 6.9-6.12) as PNG files (Agg)."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after choosing the non-interactive backend
import numpy as np  # noqa: E402

from slung_analysis.core.metrics import enu_z_to_thesis_z  # noqa: E402
from slung_analysis.core.series import AXES, RunSeries  # noqa: E402
from slung_analysis.core.summary import payload_steps  # noqa: E402
from slung_control.core.trajectory import survey_lines_from_flat  # noqa: E402
from slung_model.subsurface import subsurface_from_dict  # noqa: E402


def plot_run(
    series: RunSeries,
    out: pathlib.Path,
    label: str,
    step_time: float,
    group: int | None = None,
) -> list[pathlib.Path]:
    """Draw a run's figures into ``out``; ``group``: only ``FIGURE_GROUPS[group]``'s.

    The groups take about as long each, so two processes draw a run's figures in half the time.
    """
    out.mkdir(parents=True, exist_ok=True)
    groups = FIGURE_GROUPS if group is None else FIGURE_GROUPS[group : group + 1]
    return [
        path
        for drawers in groups
        for draw in drawers
        for path in draw(series, out, label, step_time)
    ]


def plot_drone_position(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw thesis fig. 6.9: the drone's position against the setpoint."""
    sp = series.setpoint_at(series.t) if series.setpoints else None
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, axis in enumerate(AXES):
        axes[i].plot(series.t, series.drone[:, i], label=f"drone {axis}")
        if sp is not None:
            axes[i].plot(series.t, sp[:, i], "k--", lw=1, label="setpoint")
        axes[i].set_ylabel(f"{axis} [m]" + (" (ENU, up)" if axis == "z" else ""))
        axes[i].grid(True)
        axes[i].legend(loc="lower right")
    axes[-1].set_xlabel("sim time [s]")
    fig.suptitle(f"Drone position ({label}), cf. thesis fig. 6.9")
    return [_save(fig, out / "drone_position.png")]


def plot_payload_steps(
    series: RunSeries, out: pathlib.Path, label: str, step_time: float
) -> list[pathlib.Path]:
    """Draw thesis figs. 6.10/6.11: the payload's x and y with the step's 2 % band."""
    files = []
    steps = payload_steps(series, step_time)
    for i, axis in enumerate(("x", "y")):
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(series.t, series.payload[:, i], label=f"payload {axis}")
        if steps[axis]:
            initial, target, start = steps[axis]
            band = 0.02 * abs(target - initial)
            ax.axhspan(target - band, target + band, color="g", alpha=0.2, label="2 % band")
            ax.axvline(start, color="k", lw=0.5)
        (
            ax.set_xlabel("sim time [s]"),
            ax.set_ylabel(f"payload {axis} [m] (map)"),
            ax.grid(True),
            ax.legend(),
        )
        ax.set_title(
            f"Payload {axis} ({label}), cf. thesis fig. {'6.10' if axis == 'x' else '6.11'}"
        )
        files.append(_save(fig, out / f"payload_{axis}.png"))
    return files


def plot_swing_and_heights(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw thesis fig. 6.12 (the swing) and both heights in the thesis's z-down convention."""
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(series.t, np.degrees(series.swing))
    ax.set_xlabel("sim time [s]"), ax.set_ylabel("swing angle [deg]"), ax.grid(True)
    ax.set_title(f"Payload swing ({label}), cf. thesis fig. 6.12")
    files = [_save(fig, out / "swing_angle.png")]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(series.t, enu_z_to_thesis_z(series.drone[:, 2]), label="drone z")
    ax.plot(series.t, enu_z_to_thesis_z(series.payload[:, 2]), label="payload z")
    (
        ax.set_xlabel("sim time [s]"),
        ax.set_ylabel("z [m], positive DOWN (thesis convention)"),
        ax.grid(True),
    )
    ax.legend(), ax.set_title(f"Heights in the thesis's z-down convention ({label})")
    files.append(_save(fig, out / "z_thesis_convention.png"))
    return files


def plot_heights_and_tension(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw the heights over the ground under each body, the cable tension, slack shaded.

    Over uneven ground the payload's is its box's bottom (the antenna), with the EKF's sensed
    antenna height (``slung/ground``) when the run has it.
    """
    terrain = series.terrain()
    under_drone = terrain.height_at(series.drone[:, 0], series.drone[:, 1])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    top.plot(series.t, series.drone[:, 2] - under_drone, label="drone")
    if terrain.flat:
        top.plot(series.t, series.payload[:, 2] - under_drone, label="payload (box centre)")
    else:
        top.plot(series.t, series.antenna_height(), label="antenna (box bottom)")
    if len(series.grounds):
        top.plot(series.grounds[:, 0], series.grounds[:, 5], ".", ms=2, label="antenna, sensed")
    top.axhline(0.0, color="saddlebrown", lw=1.5, label="ground")
    top.set_ylabel("height above the ground under it [m]")
    bottom.plot(series.t, series.tension, color="k", lw=0.8)
    bottom.set_ylabel("cable tension [N]")
    bottom.set_xlabel("sim time [s]")
    for ax in (top, bottom):
        ax.fill_between(
            series.t,
            0,
            1,
            where=series.slack,
            color="orange",
            alpha=0.3,
            transform=ax.get_xaxis_transform(),
            label="cable slack",
        )
        ax.grid(True)
    top.legend(loc="lower right")
    fig.suptitle(f"Heights and cable tension ({label})")
    return [_save(fig, out / "heights_tension.png")]


def plot_terrain_following(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw the ground under the payload and the antenna over it; the antenna's height error.

    Nothing over flat ground.

    Top: the true ground under the payload, the EKF's sensed ground (``slung/ground``), the
    antenna (the box's bottom). Bottom: the antenna's true and sensed height above the ground
    less the setpoint's (its target with ``height_reference: ground``).
    """
    terrain = series.terrain()
    if terrain.flat:
        return []
    ground = terrain.height_at(series.payload[:, 0], series.payload[:, 1])
    antenna = series.antenna_height()
    target = series.setpoint_at(series.t)[:, 2] if series.setpoints else np.zeros(len(series.t))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    top.plot(series.t, ground, color="saddlebrown", label="ground under the payload")
    top.plot(series.t, ground + antenna, label="antenna (box bottom)")
    g = series.grounds
    if len(g):
        top.plot(g[:, 0], g[:, 3], ".", ms=2, color="k", label="ground, sensed")
    top.set_ylabel("height in map [m]")
    bottom.plot(series.t, 100.0 * (antenna - target), label="true")
    if len(g):
        sensed_target = np.interp(g[:, 0], series.t, target)
        bottom.plot(g[:, 0], 100.0 * (g[:, 5] - sensed_target), ".", ms=2, label="sensed")
    bottom.set_ylabel("antenna height − target [cm]")
    bottom.set_xlabel("sim time [s]")
    for ax in (top, bottom):
        ax.grid(True)
        ax.legend(loc="best")
    fig.suptitle(f"Terrain following ({label})")
    return [_save(fig, out / "terrain_following.png")]


def plot_survey_map(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw the survey from above: its lines, the antenna's true track, the buried pipes.

    Nothing for a run without survey lines. A pipe is drawn along its axis across the area,
    labelled with its crown's depth.
    """
    flat = series.configuration.get("nodes", {}).get("trajectory", {}).get("survey_lines", [])
    lines = survey_lines_from_flat(flat)
    if not lines:
        return []
    fig, ax = plt.subplots(figsize=(8, 5))
    for line in lines:
        ax.plot(*np.transpose([line.start, line.end]), color="0.6", lw=3, alpha=0.5)
    ax.plot(series.payload[:, 0], series.payload[:, 1], lw=1, label="antenna (true)")
    ends = np.array([[line.start, line.end] for line in lines]).reshape(-1, 2)
    reach = float(np.ptp(ends, axis=0).max()) + 2.0
    centre = ends.mean(axis=0)
    for number, pipe in enumerate(
        subsurface_from_dict(series.configuration.get("subsurface")).pipes, start=1
    ):
        a = np.array([pipe.x, pipe.y])
        s = np.dot(centre - a, pipe.direction)
        span = a + np.outer([s - reach, s + reach], pipe.direction)
        ax.plot(span[:, 0], span[:, 1], "--", color="saddlebrown", lw=1.5)
        ax.annotate(
            f"pipe {number}: {pipe.material}, crown {pipe.depth - pipe.radius:.2f} m",
            (pipe.x, pipe.y),
            fontsize=8,
            color="saddlebrown",
        )
    low, high = ends.min(axis=0) - 1.0, ends.max(axis=0) + 1.0
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal")
    ax.set_xlabel("map x [m] (east)")
    ax.set_ylabel("map y [m] (north)")
    ax.grid(True)
    ax.legend(loc="best")
    fig.suptitle(f"Survey and what lies under it ({label})")
    return [_save(fig, out / "survey_map.png")]


def plot_tracking(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw thesis figs. 4.8-4.10: LiDAR centroid against the truth, per axis, in base_link."""
    det = series.detections
    valid = det[det[:, 2] > 0.5] if len(det) else det
    if len(valid) == 0:
        return []
    truth = series.payload_in_base_link(series.t)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, axis in enumerate(AXES):
        axes[i].plot(series.t, truth[:, i], "k-", lw=1, label="truth")
        axes[i].plot(valid[:, 0], valid[:, 3 + i], ".", ms=3, label="LiDAR centroid")
        axes[i].set_ylabel(f"{axis} [m] (base_link)"), axes[i].grid(True)
    axes[0].legend(loc="upper right"), axes[-1].set_xlabel("sim time [s]")
    fig.suptitle(
        f"Payload relative to the drone: LiDAR vs truth ({label}), cf. thesis figs. 4.8-4.10"
    )
    return [_save(fig, out / "lidar_centroid.png")]


def plot_estimation(
    series: RunSeries, out: pathlib.Path, label: str, _step_time: float
) -> list[pathlib.Path]:
    """Draw thesis figs. 4.21-4.24: the EKF's payload − drone error inside its ±1σ band."""
    est = series.estimates.within(series.t[0], series.t[-1])
    if not len(est):
        return []
    err = est.relative - series.relative_truth(est.t)
    sigma = np.sqrt(np.diagonal(est.relative_covariance, axis1=1, axis2=2))
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, axis in enumerate(AXES):
        axes[i].fill_between(
            est.t, -sigma[:, i] * 100, sigma[:, i] * 100, color="0.85", label="±1σ (EKF)"
        )
        axes[i].plot(est.t, err[:, i] * 100, lw=0.8, label="error")
        axes[i].set_ylabel(f"{axis} [cm]")
        axes[i].grid(True)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("sim time [s]")
    fig.suptitle(f"EKF payload − drone error with ±1σ ({label}), cf. thesis figs. 4.21-4.24")
    return [_save(fig, out / "ekf_error.png")]


#: The figures in two groups of about equal drawing time, each one process's share.
FIGURE_GROUPS = (
    (plot_drone_position, plot_heights_and_tension, plot_terrain_following, plot_tracking),
    (plot_estimation, plot_payload_steps, plot_swing_and_heights, plot_survey_map),
)

#: Every figure's margins [inches]: tick and axis labels left and below, the title above.
MARGINS_IN = {"left": 0.9, "right": 0.2, "bottom": 0.6, "top": 0.55}


def _save(fig, path: pathlib.Path) -> pathlib.Path:
    """Save ``fig`` with ``MARGINS_IN``: a fixed layout costs nothing, ``tight_layout`` 0.15 s."""
    width, height = fig.get_size_inches()
    fig.subplots_adjust(
        left=MARGINS_IN["left"] / width,
        right=1 - MARGINS_IN["right"] / width,
        bottom=MARGINS_IN["bottom"] / height,
        top=1 - MARGINS_IN["top"] / height,
        hspace=0.45 / (height / len(fig.axes)),
    )
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
