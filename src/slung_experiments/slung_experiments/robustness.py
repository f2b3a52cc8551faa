"""``slung robustness``: the EKF over an envelope of model error and wind, thesis filter and ours.

The envelope: payload mass off by ±25 %, cable damping off by ×0.2 / ×5, and calm air or a 2 m/s
mean wind (along x) with Dryden gusts of σ 1 m/s (0.5 m/s vertical), rotor drag on the drone
(linear, 0.3 N s/m) and pressure drag on the payload box (½ ρ C_d A |r| r, C_d 1.05 of a cube face
on its side face) — its eight corners and its centre (nominal mass and damping, 1 m/s wind, σ
0.5 m/s). The plant flies the true values; the EKF is told the nominal ones. Each case is flown
twice through the whole graph (``slung run thesis_step``, one Dask task each, own ROS domain):
with the thesis's 10-state filter and W (eq. 4.34), and with preset ``outdoor`` (the augmented
filter with the unknown forces as states, a fitted W, the ring quantization modelled and the
accelerometer). The table gives the payload − drone RMS error per axis and the share of NEES
inside the 95 % bound, against the targets.
"""

from __future__ import annotations

from dataclasses import dataclass
import itertools
import json
import pathlib

from slung_estimation.core.config import PRESETS
from slung_experiments.graph_tasks import GraphJob, run_graph_jobs
from slung_model.parameters import default

#: payload − drone RMS targets [m] over the envelope, and the consistent NEES band [%]
RMS_TARGET_M = {"x": 0.010, "y": 0.008, "z": 0.003}
NEES_BAND_PCT = (93.0, 97.0)
FILTERS = tuple(PRESETS)  # every preset of the filter, flown on the same cases
#: the drone's rotor drag [N s/m] (linear in the airspeed)
DRONE_DRAG = 0.3
#: pressure drag coefficient of a box face-on to the flow (a cube: 1.05; Hoerner, Fluid-Dynamic
#: Drag)
BOX_DRAG_COEFFICIENT = 1.05


def wind_drag() -> dict[str, float]:
    """Return the plant's drag parameters: rotor drag, the box's side face (y z) C_d A."""
    _, width, height = default("box_size")
    return {
        "wind_drone_drag": DRONE_DRAG,
        "wind_payload_drag_area": BOX_DRAG_COEFFICIENT * width * height,
    }


@dataclass(frozen=True)
class Case:
    """One point of the envelope: mass and damping factors, mean wind and gust σ."""

    mass: float
    damping: float
    wind: float
    gust: float

    @property
    def name(self) -> str:
        """Return a directory name for the case."""
        return f"m{self.mass:g}-b{self.damping:g}-w{self.wind:g}-g{self.gust:g}"

    def overrides(self) -> list[str]:
        """Return the ``--set`` of the plant's true values, the EKF kept at the nominal ones."""
        mass, damping = default("payload_mass"), default("damping")
        sets = [
            f"plant.payload_mass={mass * self.mass!r}",
            f"ekf.payload_mass={mass!r}",
            f"plant.damping={damping * self.damping!r}",
            f"ekf.damping={damping!r}",
        ]
        if self.wind or self.gust:
            sets += [
                f"plant.wind_mean=[{self.wind!r}, 0.0, 0.0]",
                f"plant.wind_sigma_horizontal={self.gust!r}",
                f"plant.wind_sigma_vertical={self.gust / 2!r}",
            ]
            sets += [f"plant.{k}={v!r}" for k, v in wind_drag().items()]
        return sets


def envelope() -> list[Case]:
    """Return the envelope's eight corners and its centre."""
    corners = [
        Case(m, b, w, g)
        for m, b, (w, g) in itertools.product((0.75, 1.25), (0.2, 5.0), ((0.0, 0.0), (2.0, 1.0)))
    ]
    return corners + [Case(1.0, 1.0, 1.0, 0.5)]


def filter_overrides(name: str) -> list[str]:
    """Return the ``--set`` of a filter of ``FILTERS``."""
    return [f"ekf.preset={name}"]


def run_robustness(
    out: pathlib.Path,
    duration: float,
    client,
    base_domain: int,
    cases: list[Case] | None = None,
    seed: int | None = None,
    presets: tuple[str, ...] | list[str] = FILTERS,
) -> list[dict]:
    """Fly every case with every filter as tasks on ``client``; write JSON, Markdown, figure.

    ``seed``: the runs' seed (sensor noise, gusts); None keeps the scenario's. ``presets``: the
    EKF presets flown (all by default).
    """
    cases = cases or envelope()
    plan = [(case, f) for case in cases for f in presets]
    seeded = () if seed is None else (f"seed={seed}",)
    jobs = [
        GraphJob(
            "thesis_step",
            str(out / case.name / f),
            (f"duration={duration}", *seeded, *case.overrides(), *filter_overrides(f)),
            ("--no-animation",),
        )
        for case, f in plan
    ]
    rows = []
    for (case, f), summary in zip(plan, run_graph_jobs(client, jobs, base_domain)):
        if "error" in summary:
            raise RuntimeError(f"the run of {case.name} with the {f} filter failed: {summary}")
        estimation = summary["estimation"]
        rows.append(
            {
                "case": case.__dict__,
                "filter": f,
                "rms_m": estimation["payload_rel_rms_m"],
                "nees_in_95_pct": estimation["nees_in_95_pct"],
                "estimates": estimation["estimates"],
                "meets_rms": all(
                    estimation["payload_rel_rms_m"][a] <= t for a, t in RMS_TARGET_M.items()
                ),
            }
        )
    (out / "robustness.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "robustness.md").write_text(robustness_markdown(rows, duration, seed))
    plot_robustness(rows, out / "robustness.png")
    return rows


def robustness_markdown(rows: list[dict], duration: float, seed: int | None = None) -> str:
    """Return the study's table (Markdown)."""
    low, high = NEES_BAND_PCT
    seeded = "" if seed is None else f", seed {seed}"
    lines = [
        f"# EKF robustness over the envelope (`slung robustness`, thesis_step, {duration:g} s"
        f"{seeded})",
        "",
        "Payload − drone RMS error (targets x ≤ 1.0, y ≤ 0.8, z ≤ 0.3 cm) and the share of NEES "
        f"inside its 95 % bound (consistent: {low:g}–{high:g} %). `thesis`: the 10-state filter "
        "with the thesis's W; `outdoor`: the augmented filter (unknown forces as states) with the "
        "LiDAR's ring quantization modelled and the accelerometer as a measurement.",
        "",
        "| payload mass | damping | wind / gust σ [m/s] | filter | RMS x / y / z [cm] | NEES in "
        "bound | RMS targets |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        c, rms = r["case"], r["rms_m"]
        lines.append(
            f"| ×{c['mass']:g} | ×{c['damping']:g} | {c['wind']:g} / {c['gust']:g} | "
            f"{r['filter']} | {rms['x'] * 100:.2f} / {rms['y'] * 100:.2f} / "
            f"{rms['z'] * 100:.2f} | {r['nees_in_95_pct']:.1f} % | "
            f"{'met' if r['meets_rms'] else 'missed'} |"
        )
    return "\n".join(lines) + "\n"


def plot_robustness(rows: list[dict], path: pathlib.Path) -> None:
    """RMS x per case and NEES share per case, both filters side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = sorted({Case(**r["case"]).name for r in rows}, key=lambda n: n)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    x = np.arange(len(names))
    flown = [f for f in FILTERS if any(r["filter"] == f for r in rows)]
    for k, f in enumerate(flown):
        chosen = {Case(**r["case"]).name: r for r in rows if r["filter"] == f}
        rms = [chosen[n]["rms_m"]["x"] * 100 for n in names]
        nees = [chosen[n]["nees_in_95_pct"] for n in names]
        axes[0].bar(x + 0.4 * k - 0.2, rms, 0.4, label=f)
        axes[1].bar(x + 0.4 * k - 0.2, nees, 0.4, label=f)
    axes[0].axhline(RMS_TARGET_M["x"] * 100, color="k", ls=":", label="target")
    axes[0].set_ylabel("payload x RMS [cm]"), axes[0].set_yscale("log"), axes[0].legend()
    axes[1].axhspan(*NEES_BAND_PCT, color="g", alpha=0.2, label="consistent")
    axes[1].set_ylabel("NEES in 95 % bound [%]"), axes[1].legend()
    axes[1].set_xticks(x, names, rotation=30, ha="right", fontsize=7)
    fig.suptitle("EKF over the envelope: mass, damping, wind")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
