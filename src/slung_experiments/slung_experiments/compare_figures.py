"""The comparison's figures: payload x and y of every controller over seeds, with bands."""

from __future__ import annotations

import pathlib
import threading

import numpy as np

from slung_experiments.compare_stats import CONDITIONS

_PLOTTING = threading.Lock()


def plot_compare(series, out: pathlib.Path, modes, problems) -> None:
    """Thesis figs. 6.9-6.12 and 6.17-6.19 for the tuned controllers, and the robustness runs.

    One figure set at a time (pyplot's state is the process's; ``slung study`` compares several
    plants at once).
    """
    with _PLOTTING:
        _plot_compare(series, out, modes, problems)


def _plot_compare(series, out: pathlib.Path, modes, problems) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def nominal(mode):
        return series[(mode, "tuned", "nominal")]

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, axis in enumerate(("x", "y", "z")):
        for mode in modes:
            a = nominal(mode)
            axes[i].plot(a["time"], a["drone"][:, i], label=mode.upper())
        axes[i].plot(a["time"], a["setpoint"][:, i], "k--", lw=1, label="setpoint")
        (
            axes[i].set_ylabel(f"drone {axis} [m]" + (" (ENU, up)" if axis == "z" else "")),
            axes[i].grid(True),
        )
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("sim time [s]")
    fig.suptitle("Drone position, tuned controllers (cf. thesis figs. 6.9, 6.17)")
    _save(fig, out / "drone_position.png", plt)
    for i, axis in enumerate(("x", "y")):
        fig, ax = plt.subplots(figsize=(8, 4))
        for mode in modes:
            a = nominal(mode)
            ax.plot(a["time"], a["payload"][:, i], label=mode.upper())
        t = problems[modes[0]].targets
        band = 0.02 * abs(t.target[i] - t.initial[i])
        ax.axhspan(t.target[i] - band, t.target[i] + band, color="g", alpha=0.2, label="2 % band")
        (
            ax.set_xlabel("sim time [s]"),
            ax.set_ylabel(f"payload {axis} [m]"),
            ax.grid(True),
            ax.legend(),
        )
        figs = "6.10, 6.18" if axis == "x" else "6.11, 6.19"
        ax.set_title(f"Payload {axis}, tuned controllers (cf. thesis figs. {figs})")
        _save(fig, out / f"payload_{axis}.png", plt)
    fig, ax = plt.subplots(figsize=(8, 4))
    for mode in modes:
        a = nominal(mode)
        ax.plot(a["time"], np.degrees(a["swing"]), label=mode.upper())
    ax.set_xlabel("sim time [s]"), ax.set_ylabel("swing [deg]"), ax.grid(True), ax.legend()
    ax.set_title("Payload swing, tuned controllers (cf. thesis fig. 6.12)")
    _save(fig, out / "swing_angle.png", plt)
    fig, axes = plt.subplots(
        len(modes), 1, figsize=(8, 2.6 * len(modes)), sharex=True, squeeze=False
    )
    for row, mode in enumerate(modes):
        ax = axes[row, 0]
        for condition in CONDITIONS:
            a = series[(mode, "tuned", condition)]
            ax.plot(a["time"], a["drone"][:, 0] - a["setpoint"][:, 0], label=condition, lw=0.8)
        ax.set_ylabel(f"{mode.upper()} x error [m]"), ax.grid(True)
    axes[0, 0].legend(loc="upper right")
    axes[-1, 0].set_xlabel("sim time [s]")
    fig.suptitle("Drone x drift under delay and gusts (cf. thesis §6.3)")
    _save(fig, out / "robustness_x.png", plt)
    fig, axes = plt.subplots(
        len(modes), 1, figsize=(8, 2.6 * len(modes)), sharex=True, squeeze=False
    )
    for row, mode in enumerate(modes):
        a = series[(mode, "tuned", "nominal")]
        axes[row, 0].plot(a["time"], np.asarray(a["torque"])[:, 0], lw=0.5, label="roll torque")
        axes[row, 0].set_ylabel(f"{mode.upper()} τx [N m]"), axes[row, 0].grid(True)
    axes[-1, 0].set_xlabel("sim time [s]")
    fig.suptitle("Roll torque commands (cf. thesis fig. 6.23, chattering)")
    _save(fig, out / "torque_roll.png", plt)


def _save(fig, path: pathlib.Path, plt) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
