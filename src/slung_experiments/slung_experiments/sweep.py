"""``slung sweep``: the cable-length study of the thesis's future work.

Runs ``qdrone_tracking`` for each cable length (hovering L + 0.4 m above the ground, so the
payload clears it), collects the EKF's payload error per axis, and plots RMS error against L with
the VLP-16's limits marked: the blind zone (the top face closer than ``min_range``) and the
±15° beam fan (the largest x swing the fan still sees, tan 15° · L).
"""

from __future__ import annotations

import json
import math
import pathlib

from slung_experiments.graph_tasks import GraphJob, run_graph_jobs

BOX_HEIGHT = 0.15


def length_job(length: float, out: pathlib.Path, duration: float) -> GraphJob:
    """Return the ``slung run`` of one cable length: hover L + 0.4 m up, step 0.5 m in x, y."""
    z = length + 0.4
    waypoints = [0.0, 0.0, 0.0, z, 5.0, 0.5, 0.0, z, 15.0, 0.5, 0.5, z, 25.0, 0.0, 0.0, z]
    return GraphJob(
        "qdrone_tracking",
        str(out / f"L{length:.2f}"),
        (
            f"cable_length={length}",
            f"duration={duration}",
            f"plant.initial_drone_position=[0.0, 0.0, {z}]",
            f"trajectory.waypoints={waypoints}",
        ),
        ("--no-animation",),
    )


def run_sweep(
    lengths: list[float], out: pathlib.Path, duration: float, client, base_domain: int
) -> list[dict]:
    """One graph run per length, as tasks on ``client``; returns the rows of ``sweep.json``."""
    jobs = [length_job(length, out, duration) for length in lengths]
    rows = []
    for length, summary in zip(lengths, run_graph_jobs(client, jobs, base_domain)):
        if "error" in summary:
            raise RuntimeError(f"the run of L = {length:.2f} m failed: {summary['error']}")
        row = {
            "cable_length_m": length,
            "estimation": summary["estimation"],
            "tracker": {k: summary["tracker"][k] for k in ("frames", "valid", "invalid")},
            "max_swing_deg": summary["max_swing_deg"],
        }
        rows.append(row)
        est = row["estimation"]["payload_rel_rms_m"] or {}
        print(
            f"  L = {length:.2f} m: tracker {row['tracker']['valid']}/{row['tracker']['frames']} "
            "valid, "
            f"EKF payload RMS x {est.get('x', float('nan')) * 100:.2f} cm, y "
            f"{est.get('y', float('nan')) * 100:.2f} cm"
        )
    (out / "sweep.json").write_text(json.dumps(rows, indent=2) + "\n")
    plot_sweep(rows, out / "sweep.png", min_range=0.5)
    return rows


def plot_sweep(rows: list[dict], path: pathlib.Path, min_range: float) -> None:
    """RMS payload error per axis against cable length, with the sensor's limits."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lengths = [r["cable_length_m"] for r in rows]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for axis in ("x", "y", "z"):
        values = [
            (r["estimation"]["payload_rel_rms_m"] or {}).get(axis, math.nan) * 100 for r in rows
        ]
        ax.plot(lengths, values, "o-", label=f"EKF payload − drone {axis}")
    blind = min_range + BOX_HEIGHT / 2
    ax.axvspan(0, blind, color="r", alpha=0.15, label=f"blind zone (top face < {min_range} m)")
    ax2 = ax.twinx()
    ax2.plot(
        lengths,
        [math.tan(math.radians(15)) * L for L in lengths],
        "k:",
        label="beam fan reach in x, tan15°·L",
    )
    ax2.set_ylabel("largest x offset the ±15° fan sees [m]")
    ax.set_xlabel("cable length L [m]"), ax.set_ylabel("RMS error [cm]"), ax.grid(True)
    ax.set_xlim(0, max(lengths) * 1.05)
    lines = ax.get_legend_handles_labels()
    more = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="upper left", fontsize=8)
    ax.set_title("qdrone_tracking: payload estimate error against cable length")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
