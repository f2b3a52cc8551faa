"""``slung study plants``: IO against FO across a grid of plants (the thesis's future work, ch. 7).

The thesis closes by asking for "the response of various non-linear plants using both
integer-order and fractional-order controllers tuned using numerical optimizers", to find where
fractional order is better. For each plant of a grid (cable length, payload-to-drone mass ratio,
cable damping scale) this runs ``slung compare``'s core for IO and FO alone: PSO per seed until
the stall rule (the iteration cap as a safety), then the tuned gains flown nominally, with the
10 ms feedback delay and in gusts, and compare's verdict per condition and figure (one
controller is better only when every seed of it beats every seed of the other).

A plant is the scenario with its plant parameters overridden; the drone's start and every
setpoint's height move with the cable so that the payload starts as high above the ground as in
the scenario. Each plant gets its own directory (``compare.json``, ``compare.md``, the tunings'
checkpoints); a plant whose ``compare.json`` was written for the same settings is read back, and
an unfinished one resumes its tunings from their checkpoints, so a stopped study resumes.
``study.json``, ``study.md`` and ``study.png`` (where FO beats IO, per figure of merit) gather
the plants.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
import itertools
import json
import pathlib
import threading
import time
from typing import Any

import yaml

from slung_bringup.core.scenario import Scenario, ScenarioError, load_scenario, share_dirs
from slung_experiments.compare import condition_definitions, run_compare
from slung_experiments.compare_markdown import HEADLINE_LABELS
from slung_experiments.compare_stats import CONDITIONS, HEADLINE
from slung_model.parameters import PHYSICAL_PARAMETERS
from slung_tuning.cluster import cluster_threads, describe

MODES = ("io", "fo")
AXES = ("cable_length", "mass_ratio", "damping_scale")
VERDICT_CODE = {"FO": 1, "overlap": 0, "IO": -1}
_WRITING = threading.Lock()  # study.json, written by the plants' threads


@dataclass(frozen=True)
class Plant:
    """One plant of the grid: cable length L [m], payload/drone mass ratio, damping × scenario."""

    cable_length: float
    mass_ratio: float
    damping_scale: float

    @property
    def name(self) -> str:
        """Directory name, e.g. ``L1-r0.16-b1``."""
        return f"L{self.cable_length:g}-r{self.mass_ratio:g}-b{self.damping_scale:g}"

    def settings(self, base: Scenario) -> list[str]:
        """``--set`` overrides that turn ``base`` into this plant (heights follow the cable)."""
        plant = base.nodes.get("plant", {})

        def value(name: str) -> float:
            return float(plant.get(name, PHYSICAL_PARAMETERS[name].default))

        lift = self.cable_length - value("cable_length")
        start = list(plant.get("initial_drone_position", [0.0, 0.0, value("cable_length")]))
        start[2] += lift
        waypoints = list(base.nodes.get("trajectory", {}).get("waypoints", []))
        for i in range(3, len(waypoints), 4):  # rows of t x y z
            waypoints[i] += lift
        sets = [
            f"plant.cable_length={self.cable_length!r}",
            f"plant.payload_mass={self.mass_ratio * value('drone_mass')!r}",
            f"plant.damping={self.damping_scale * value('damping')!r}",
            f"plant.initial_drone_position={[round(v, 9) for v in start]}",
        ]
        if waypoints:
            sets.append(f"trajectory.waypoints={[round(v, 9) for v in waypoints]}")
        return sets


def grid_dirs() -> list[pathlib.Path]:
    """Where named grids (``studies/<name>.yaml``) are looked up: share, then the source tree."""
    return share_dirs("slung_experiments", "studies")


def load_grid(name_or_path: str) -> tuple[str, list[Plant]]:
    """Read a grid YAML: ``axes`` (every combination) or ``plants`` (a list); name and plants.

    Each plant or axis gives ``cable_length``, ``mass_ratio`` and ``damping_scale``.
    """
    path = pathlib.Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        found = [d / f"plants-{name_or_path}.yaml" for d in grid_dirs()]
        path = next((p for p in found if p.exists()), found[-1])
    if not path.exists():
        raise ValueError(f"no plant grid '{name_or_path}' ({path} does not exist)")
    data = yaml.safe_load(path.read_text()) or {}
    if "axes" in data:
        axes = data["axes"]
        missing = [a for a in AXES if a not in axes]
        if missing:
            raise ValueError(f"{path}: axes lack {missing}")
        rows = [dict(zip(AXES, combo)) for combo in itertools.product(*(axes[a] for a in AXES))]
    else:
        rows = data.get("plants") or []
    plants = []
    for row in rows:
        if set(row) != set(AXES):
            raise ValueError(f"{path}: a plant must give exactly {AXES}, got {sorted(row)}")
        plants.append(Plant(*(float(row[a]) for a in AXES)))
    if not plants:
        raise ValueError(f"{path}: no plants (give 'axes' or 'plants')")
    return path.stem, plants


def plant_scenario(
    scenario_name: str, plant: Plant, overrides: list[str]
) -> tuple[Scenario, list[str]]:
    """Return the scenario of ``plant`` and the plant's ``--set`` settings.

    The scenario is the base with ``overrides``, then those settings.
    """
    settings = plant.settings(load_scenario(scenario_name, overrides))
    try:
        return load_scenario(scenario_name, [*overrides, *settings]), settings
    except ScenarioError as exc:
        raise ValueError(f"plant {plant.name}: {exc}") from exc


def study_plant(
    scenario_name: str,
    plant: Plant,
    out: pathlib.Path,
    iterations: int,
    swarm: int | None,
    seeds: list[int],
    client,
    overrides: list[str],
    threads: int | None = None,
) -> dict[str, Any]:
    """Tune and fly IO and FO on one plant (or read its finished ``compare.json``)."""
    scenario, settings = plant_scenario(scenario_name, plant, overrides)
    key = {
        "overrides": list(overrides),
        "plant": settings,
        "seeds": seeds,
        "cap": iterations,
        "conditions": condition_definitions(),
    }
    key = json.loads(json.dumps(key, default=float))  # as it reads back (tuples as lists)
    done = out / "compare.json"
    if done.exists():
        earlier = json.loads(done.read_text())
        if earlier.get("study_key") == key:
            print(f"slung study: {plant.name} read from {done}", flush=True)
            return earlier
    print(f"slung study: {plant.name} ({', '.join(settings[:3])})", flush=True)
    summary = run_compare(
        scenario, out, iterations, swarm, seeds, client, graph=False, modes=MODES, threads=threads
    )
    summary["study_key"] = key
    done.write_text(json.dumps(summary, indent=2, default=float))
    return summary


def plant_entry(plant: Plant, summary: dict[str, Any]) -> dict[str, Any]:
    """One plant of ``study.json``: its axes, verdict, medians and how its tunings stopped."""
    aggregate = summary["aggregate"]
    return {
        "name": plant.name,
        "cable_length": plant.cable_length,
        "mass_ratio": plant.mass_ratio,
        "damping_scale": plant.damping_scale,
        "fo_versus_io": summary["fo_versus_io"],
        "median": {
            mode: {c: {k: aggregate[mode][c][k]["median"] for k in HEADLINE} for c in CONDITIONS}
            for mode in MODES
        },
        "tunings": [
            {k: r[k] for k in ("controller", "seed", "iterations", "stop_reason", "cost")}
            for r in summary["runs"]
        ],
        "wall_time_s": summary["wall_time_s"],
    }


def run_study(
    scenario_name: str,
    grid: str,
    out: pathlib.Path,
    iterations: int,
    swarm: int | None,
    seeds: list[int],
    client,
    overrides: list[str] | None = None,
) -> dict[str, Any]:
    """Study every plant of ``grid`` in turn; write ``study.json``, ``study.md``, ``study.png``.

    Each plant's tunings run side by side on the cluster (``compare.tune_all``), and as many
    plants at once as the cluster has threads for all their tunings (one plant at a time on 2
    cores; a cluster of 64 threads flies ten); ``study.json`` is rewritten after each plant.
    """
    started = time.perf_counter()
    overrides = list(overrides or [])
    grid_name, plants = load_grid(grid)
    for plant in plants:  # refuse a grid with an unflyable plant before tuning any
        plant_scenario(scenario_name, plant, overrides)
    out.mkdir(parents=True, exist_ok=True)
    study: dict[str, Any] = {
        "scenario": scenario_name,
        "grid": grid_name,
        "overrides": overrides,
        "seeds": seeds,
        "iterations_cap": iterations,
        "cluster": describe(client),
        "plants": [],
    }
    threads = cluster_threads(client)
    at_once = max(1, min(len(plants), threads // (len(MODES) * len(seeds))))
    done: dict[Plant, dict[str, Any]] = {}
    spans: dict[str, list[float]] = {}

    def one(plant: Plant) -> None:
        began = time.perf_counter() - started
        summary = study_plant(
            scenario_name,
            plant,
            out / plant.name,
            iterations,
            swarm,
            seeds,
            client,
            overrides,
            threads // at_once,
        )
        with _WRITING:  # study.json holds the plants done so far, in the grid's order
            done[plant] = plant_entry(plant, summary)
            # when each plant ran within this study (s from its start): shows which overlapped
            spans[plant.name] = [began, time.perf_counter() - started]
            study["plant_spans_s"] = spans
            study["plants"] = [done[p] for p in plants if p in done]
            study["wall_time_s"] = time.perf_counter() - started
            study["plants_wall_time_s"] = sum(e["wall_time_s"] for e in study["plants"])
            (out / "study.json").write_text(json.dumps(study, indent=2, default=float))

    with ThreadPoolExecutor(at_once) as pool:
        list(pool.map(one, plants))
    (out / "study.md").write_text(study_markdown(study))
    plot_study(study, out / "study.png")
    return study


def fo_wins(entry: dict[str, Any], condition: str) -> tuple[int, int]:
    """How many figures FO and IO win on every seed for one plant and condition."""
    verdict = entry["fo_versus_io"][condition].values()
    return sum(v == "FO" for v in verdict), sum(v == "IO" for v in verdict)


def study_markdown(study: dict[str, Any]) -> str:
    """Return the report: the verdict per plant and condition, then per figure of merit."""
    tunings = [t for e in study["plants"] for t in e["tunings"]]
    capped = sum(t["stop_reason"].startswith("iteration cap") for t in tunings)
    lines = [
        f"# IO against FO across plants ({study['grid']} grid, {study['scenario']})",
        "",
        f"Seeds {study['seeds']}; PSO until the stall rule or the cap of "
        f"{study['iterations_cap']} iterations ({capped} of {len(tunings)} tunings stopped by "
        f"the cap); overrides {study['overrides'] or 'none'}; cluster "
        f"{study['cluster']['workers']} workers, {study['cluster']['threads']} threads "
        f"({study['cluster']['machine']}); the plants' tunings and flights took "
        f"{study['plants_wall_time_s'] / 60:.1f} min (this run, which read back the plants done "
        f"before it: {study['wall_time_s'] / 60:.1f} min).",
        "",
        "A figure counts for one controller only when every seed of it beats every seed of the "
        "other (`slung compare`'s rule). Cells: figures FO wins / figures IO wins, of "
        f"{len(HEADLINE)}.",
        "",
        "| plant | L [m] | m/M | damping × | "
        + " | ".join(CONDITIONS)
        + " | median cost IO / FO |",
        "|---|---|---|---|" + "---|" * len(CONDITIONS) + "---|",
    ]
    for e in study["plants"]:
        cells = [f"{fo} / {io}" for fo, io in (fo_wins(e, c) for c in CONDITIONS)]
        cost = " / ".join(f"{e['median'][m]['nominal']['cost']:.2f}" for m in MODES)
        lines.append(
            f"| {e['name']} | {e['cable_length']:g} | {e['mass_ratio']:g} | "
            f"{e['damping_scale']:g} | " + " | ".join(cells) + f" | {cost} |"
        )
    for condition in CONDITIONS:
        lines += [
            "",
            f"## {condition}: the better controller per figure (– : the seeds overlap)",
            "",
            "| plant | " + " | ".join(HEADLINE_LABELS[k][0] for k in HEADLINE) + " |",
            "|---|" + "---|" * len(HEADLINE),
        ]
        for e in study["plants"]:
            verdict = e["fo_versus_io"][condition]
            marks = ["–" if verdict[k] == "overlap" else verdict[k] for k in HEADLINE]
            lines.append(f"| {e['name']} | " + " | ".join(marks) + " |")
    lines += ["", "Tunings (iterations, how they stopped):", ""]
    for e in study["plants"]:
        stops = ", ".join(
            f"{t['controller'].upper()} seed {t['seed']}: {t['iterations']} ({t['stop_reason']})"
            for t in e["tunings"]
        )
        lines.append(f"- {e['name']}: {stops}")
    return "\n".join(lines) + "\n"


def plot_study(study: dict[str, Any], path: pathlib.Path) -> None:
    """One panel per condition: plants × figures of merit, blue where FO wins, orange for IO."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.colors import ListedColormap
    import matplotlib.pyplot as plt
    import numpy as np

    plants = study["plants"]
    fig, axes = plt.subplots(
        1, len(CONDITIONS), figsize=(4.2 * len(CONDITIONS), 2.6 + 0.45 * len(plants)), sharey=True
    )
    cmap = ListedColormap(["tab:orange", "0.85", "tab:blue"])
    for ax, condition in zip(axes, CONDITIONS):
        codes = np.array(
            [[VERDICT_CODE[e["fo_versus_io"][condition][k]] for k in HEADLINE] for e in plants]
        )
        ax.imshow(codes, cmap=cmap, vmin=-1, vmax=1, aspect="auto")
        ax.set_xticks(range(len(HEADLINE)), [HEADLINE_LABELS[k][0] for k in HEADLINE])
        ax.tick_params(axis="x", rotation=60, labelsize=7)
        ax.set_yticks(range(len(plants)), [e["name"] for e in plants])
        ax.set_title(condition)
    fig.suptitle("Where FO (blue) or IO (orange) is better on every seed; grey: overlap")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
