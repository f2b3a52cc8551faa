"""``slung tune``: PSO tuning of a controller on a scenario (thesis §6.2.2).

The scenario's plant, controller and trajectory parameters are resolved exactly as the nodes
resolve them (defaults, then the scenario's values), and turned into the same core objects, so
the tuner flies what ``slung run`` flies — minus ROS. The swarm is flown in batched ``ClosedLoop``
blocks (``slung_tuning.tuning``), one Dask task per block (``slung_tuning.cluster``); the
optimizer is ``slung_tuning.pso``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import pathlib
import sys
import time

import numpy as np
import yaml

from slung_bringup.core.configuration import node_values
from slung_bringup.core.scenario import Scenario, share_dirs
from slung_control.core.config import (
    TRAJECTORY_PARAMETERS,
    build_config,
    build_trajectory,
    controller_parameters,
)
from slung_control.core.gains import DEFAULT_GAINS
from slung_model.parameters import ParamSpec
from slung_sim.core.config import PLANT_PARAMETERS, build_simulation
from slung_sim.core.wind import WindConfig
from slung_tuning.cluster import SwarmEvaluator
from slung_tuning.objective import step_targets
from slung_tuning.pso import ParticleSwarm, PsoConfig, PsoResult, SwarmState
from slung_tuning.tuning import TuningProblem


def _bounds_file() -> pathlib.Path:
    """slung_tuning's ``config/tuning_bounds.yaml``, installed or in the source tree."""
    candidates = share_dirs("slung_tuning", "config", "tuning_bounds.yaml")
    return next((c for c in candidates if c.exists()), candidates[-1])


def load_bounds(
    mode: str, path: str | pathlib.Path | None = None
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Tuned names and their lower/upper bounds for ``mode`` from the bounds YAML."""
    path = pathlib.Path(path) if path else _bounds_file()
    table = yaml.safe_load(path.read_text()).get(mode)
    if not table:
        raise ValueError(f"{path} has no bounds for mode '{mode}'")
    expected = DEFAULT_GAINS[mode].tunable_names(mode)
    unknown = sorted(set(table) - set(expected))
    if unknown:
        raise ValueError(f"{path}: unknown gain(s) for mode '{mode}': {', '.join(unknown)}")
    names = [n for n in expected if n in table]
    lower = np.array([float(table[n][0]) for n in names])
    upper = np.array([float(table[n][1]) for n in names])
    return names, lower, upper


def tuning_problem(
    scenario: Scenario,
    mode: str | None = None,
    wind: WindConfig | None = None,
) -> TuningProblem:
    """Return the core problem of flying ``scenario`` in ``mode`` (default: the scenario's)."""
    mode = mode or scenario.controller_mode
    plant_p = node_values(scenario.node_parameters("plant"), PLANT_PARAMETERS, "plant")
    sim = build_simulation(plant_p)
    controller_own = dict(scenario.node_parameters("controller"))
    controller_own["mode"] = mode
    specs = [ParamSpec("mode", mode, "controller law")] + controller_parameters(mode)
    controller = build_config(node_values(controller_own, specs, "controller"))
    trajectory_p = node_values(
        scenario.node_parameters("trajectory"), TRAJECTORY_PARAMETERS, "trajectory"
    )
    trajectory = build_trajectory(trajectory_p)
    config = sim.plant.config
    return TuningProblem(
        config,
        sim.plant.state.copy(),
        sim.sensors,
        trajectory,
        float(scenario.duration),
        controller,
        step_targets(trajectory, sim.plant.state, config.params),
        wind if wind is not None else (sim.wind.config if sim.wind else None),
    )


@dataclass
class TuneOutcome:
    """What a tuning run produced."""

    mode: str
    names: list[str]
    result: PsoResult
    initial_cost: float
    gains: dict[str, float]
    wall_time_s: float  # of the search, every session that resumed its checkpoint included
    evaluations: int


def tune(
    problem: TuningProblem,
    mode: str,
    config: PsoConfig,
    client,
    checkpoint: pathlib.Path | None = None,
    bounds: str | pathlib.Path | None = None,
    quiet: bool = False,
    blocks: int | None = None,
    label: str = "",
) -> TuneOutcome:
    """Run PSO on ``problem`` with ``client``'s cluster; the default gains are one particle.

    ``blocks``: tasks per swarm evaluation (default: the cluster's threads). ``label``: the
    progress is then one line per iteration with that prefix, for tunings that run side by side.
    """
    names, lower, upper = load_bounds(mode, bounds)
    start_flat = problem.controller.gains.to_flat()
    initial = np.array([start_flat[n] for n in names])
    swarm = ParticleSwarm(lower, upper, config, initial=initial)
    bar = ProgressBar(config.max_iterations, quiet, label=label)
    evaluate = SwarmEvaluator(problem, names, client, blocks)
    result = swarm.run(evaluate, checkpoint, bar.update)
    bar.close()
    inside = np.array_equal(np.clip(initial, lower, upper), initial)
    if inside and result.start_costs:  # the default gains were particle 0 of the start swarm
        initial_cost = float(result.start_costs[0])
    else:  # clipped into the box, or an older checkpoint: fly them as they are
        initial_cost = client.submit(problem.evaluate_one, names, initial, pure=False).result()
    gains = dict(start_flat)
    gains.update({n: float(v) for n, v in zip(names, result.best)})
    return TuneOutcome(
        mode,
        names,
        result,
        float(initial_cost),
        gains,
        result.elapsed_s,
        evaluate.evaluations,
    )


class ProgressBar:
    """Iteration, best cost, elapsed and estimated remaining time on stderr.

    One redrawn line, or with a ``label`` one line per iteration (several tunings at once). The
    estimate is the pace of this process's iterations (a resumed run's earlier ones are not
    counted) times the iterations left to the cap; the stall rule may stop it sooner.
    """

    def __init__(self, total: int, quiet: bool = False, width: int = 30, label: str = ""):
        self.total, self.quiet, self.width, self.label = total, quiet, width, label
        self.started = time.perf_counter()
        self.first: int | None = None
        self.paced_from = self.started

    def update(self, state: SwarmState) -> None:
        """Redraw for the state after an iteration."""
        if self.quiet:
            return
        done = state.iteration
        now = time.perf_counter()
        if self.first is None:
            self.first, self.paced_from = done, now
        elapsed = now - self.started
        ran = done - self.first
        eta = (now - self.paced_from) / ran * (self.total - done) if ran else float("nan")
        text = (
            f"iteration {done}/{self.total} best cost {state.best_cost:.4f}  {elapsed:6.0f} s "
            f"elapsed, <= {eta:5.0f} s left"
        )
        if self.label:
            sys.stderr.write(f"  {self.label}: {text}\n")
        else:
            filled = int(self.width * done / max(self.total, 1))
            sys.stderr.write(f"\r  [{'#' * filled}{'.' * (self.width - filled)}] {text} ")
        sys.stderr.flush()

    def close(self) -> None:
        """End the line."""
        if not self.quiet and not self.label:
            sys.stderr.write("\n")


def write_gains_yaml(
    path: pathlib.Path, mode: str, gains: dict[str, float], comment: str = ""
) -> None:
    """Write a ``--params-file`` for the controller node (any namespace: ``/**/controller``)."""
    params = {"mode": mode}
    params.update({k: float(v) for k, v in gains.items()})
    header = "".join(f"# {line}\n" for line in comment.splitlines())
    path.write_text(
        header + yaml.safe_dump({"/**/controller": {"ros__parameters": params}}, sort_keys=False)
    )


def read_gains_yaml(path: str | pathlib.Path) -> tuple[str, dict[str, float]]:
    """(mode, gains) of a file written by ``write_gains_yaml``."""
    data = yaml.safe_load(pathlib.Path(path).read_text())
    params = dict(next(iter(data.values()))["ros__parameters"])
    mode = str(params.pop("mode"))
    return mode, {k: float(v) for k, v in params.items()}


def convergence_plot(histories: dict[str, list[float]], path: pathlib.Path) -> None:
    """Best cost against iteration, one line per tuning run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for label, history in histories.items():
        ax.plot(range(len(history)), history, marker=".", label=label)
    ax.set_xlabel("iteration")
    ax.set_ylabel("best cost (eq. 6.46)")
    ax.set_title("PSO convergence")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def default_config(iterations: int, swarm: int | None, seed: int) -> PsoConfig:
    """Return the thesis's stop rule (20 stall iterations, 1e-3) with an iteration cap."""
    return replace(PsoConfig(), max_iterations=iterations, swarm_size=swarm, seed=seed)
