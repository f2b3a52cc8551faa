"""Particle swarm optimization with a whole-swarm objective, seeded and resumable, ROS-free.

Global-best PSO (Kennedy & Eberhart, with the constriction-equivalent inertia 0.7298 and
acceleration 1.49618 of Clerc & Kennedy) as MATLAB's ``particleswarm`` is used in thesis §6.2.2:
swarm size min(100, 10·nvars), positions kept in the bounds by reflection (default: a gain that
overshoots a bound comes back inside, its velocity reversed), by clipping with the velocity zeroed
(MATLAB's way) or periodically (pyswarms' default), and the thesis's stop rule — the best cost
changed by less than
``tolerance`` (relative) over ``stall_iterations`` iterations — or an iteration cap. The objective
takes the whole swarm (N, d) and returns N costs, so a batched simulation evaluates it at once.
All randomness comes from one ``numpy.random.Generator`` whose state goes into the checkpoint:
a resumed run continues exactly as the uninterrupted one would have.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
import json
import math
import os
from pathlib import Path
import time
from typing import Callable

import numpy as np

SwarmObjective = Callable[[np.ndarray], np.ndarray]
BOUNDARIES = ("reflect", "clip", "periodic")


@dataclass(frozen=True)
class PsoConfig:
    """Swarm size (None: min(100, 10·d)), coefficients, stop rule and seed."""

    swarm_size: int | None = None
    max_iterations: int = 100
    stall_iterations: int = 20
    tolerance: float = 1e-3
    inertia: float = 0.7298
    cognitive: float = 1.49618
    social: float = 1.49618
    max_velocity_fraction: float = 0.5  # |v| ≤ fraction · (upper − lower) per dimension
    boundary: str = "reflect"  # reflect | clip | periodic
    seed: int = 0

    def __post_init__(self) -> None:
        if self.boundary not in BOUNDARIES:
            raise ValueError(
                f"parameter 'boundary' must be one of {BOUNDARIES}, got '{self.boundary}'"
            )
        for name in ("max_iterations", "stall_iterations"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise ValueError(
                    f"parameter '{name}' must be an integer >= 1, got {getattr(self, name)!r}"
                )
        if self.swarm_size is not None and not (
            isinstance(self.swarm_size, int) and self.swarm_size >= 2
        ):
            raise ValueError(
                f"parameter 'swarm_size' must be an integer >= 2, got {self.swarm_size!r}"
            )

    def size_for(self, dimensions: int) -> int:
        """Return the swarm size for ``dimensions`` variables."""
        return self.swarm_size if self.swarm_size else min(100, 10 * dimensions)


@dataclass
class SwarmState:
    """Everything a run needs to continue: positions, velocities, bests, history and the RNG."""

    iteration: int
    positions: np.ndarray
    velocities: np.ndarray
    costs: np.ndarray
    personal_best: np.ndarray
    personal_best_cost: np.ndarray
    best: np.ndarray
    best_cost: float
    history: list[float] = field(default_factory=list)
    rng_state: dict = field(default_factory=dict)
    elapsed_s: float = 0.0  # wall time of the search so far, over every run that resumed it
    start_costs: list[float] = field(default_factory=list)  # of the ``initial`` rows, at start

    def save(self, path: str | os.PathLike) -> None:
        """Write the checkpoint atomically (a killed run leaves the previous one intact)."""
        data = {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()
        }
        tmp = Path(f"{path}.tmp")
        tmp.write_text(json.dumps(data))
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> "SwarmState":
        """Read a checkpoint written by ``save``."""
        data = json.loads(Path(path).read_text())
        arrays = (
            "positions",
            "velocities",
            "costs",
            "personal_best",
            "personal_best_cost",
            "best",
        )
        return cls(
            **{k: (np.asarray(v, dtype=float) if k in arrays else v) for k, v in data.items()}
        )


@dataclass(frozen=True)
class PsoResult:
    """Best position and cost, iterations run, why it stopped and the best cost per iteration.

    ``stopped_by`` is ``"stall"`` (the thesis's rule) or ``"cap"`` (the iteration cap); ``reason``
    says it in words.
    """

    best: np.ndarray
    best_cost: float
    iterations: int
    reason: str
    history: list[float]
    stopped_by: str = "cap"
    elapsed_s: float = 0.0  # wall time of the search, every resumed run's included
    start_costs: tuple[float, ...] = ()  # of the ``initial`` rows (clipped into the box)


class ParticleSwarm:
    """Minimizes a whole-swarm objective over a box."""

    def __init__(
        self, lower, upper, config: PsoConfig = PsoConfig(), initial: np.ndarray | None = None
    ):
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != self.upper.shape or self.lower.ndim != 1:
            raise ValueError("bounds must be two vectors of one length")
        if not np.all(self.upper > self.lower):
            bad = int(np.argmin(self.upper - self.lower))
            raise ValueError(
                f"bound {bad}: upper {self.upper[bad]} must exceed lower {self.lower[bad]}"
            )
        self.config = config
        self.initial = None if initial is None else np.atleast_2d(np.asarray(initial, dtype=float))
        self.size = config.size_for(len(self.lower))

    def start(self, objective: SwarmObjective) -> SwarmState:
        """Uniform initial swarm (rows of ``initial`` first), evaluated once."""
        rng = np.random.default_rng(self.config.seed)
        span = self.upper - self.lower
        positions = self.lower + rng.random((self.size, len(self.lower))) * span
        if self.initial is not None:
            count = min(len(self.initial), self.size)
            positions[:count] = np.clip(self.initial[:count], self.lower, self.upper)
        velocities = (
            (rng.random(positions.shape) * 2.0 - 1.0)
            * span
            * self.config.max_velocity_fraction
            * 0.1
        )
        costs = self._evaluate(objective, positions)
        best = int(np.argmin(costs))
        given = 0 if self.initial is None else min(len(self.initial), self.size)
        return SwarmState(
            0,
            positions,
            velocities,
            costs,
            positions.copy(),
            costs.copy(),
            positions[best].copy(),
            float(costs[best]),
            [float(costs[best])],
            rng.bit_generator.state,
            start_costs=costs[:given].tolist(),
        )

    def iterate(self, state: SwarmState, objective: SwarmObjective) -> SwarmState:
        """One velocity/position update and evaluation of the whole swarm."""
        c = self.config
        rng = np.random.default_rng()
        rng.bit_generator.state = state.rng_state
        r1, r2 = rng.random(state.positions.shape), rng.random(state.positions.shape)
        vmax = c.max_velocity_fraction * (self.upper - self.lower)
        velocities = (
            c.inertia * state.velocities
            + c.cognitive * r1 * (state.personal_best - state.positions)
            + c.social * r2 * (state.best - state.positions)
        )
        velocities = np.clip(velocities, -vmax, vmax)
        positions, velocities = self._keep_inside(state.positions + velocities, velocities)
        costs = self._evaluate(objective, positions)
        improved = costs < state.personal_best_cost
        personal_best = np.where(improved[:, None], positions, state.personal_best)
        personal_best_cost = np.where(improved, costs, state.personal_best_cost)
        i = int(np.argmin(personal_best_cost))
        best, best_cost = (
            (personal_best[i].copy(), float(personal_best_cost[i]))
            if personal_best_cost[i] < state.best_cost
            else (state.best, state.best_cost)
        )
        return SwarmState(
            state.iteration + 1,
            positions,
            velocities,
            costs,
            personal_best,
            personal_best_cost,
            best,
            best_cost,
            state.history + [best_cost],
            rng.bit_generator.state,
            start_costs=state.start_costs,
        )

    def stop_rule(self, state: SwarmState) -> tuple[str, str] | None:
        """Which rule stops the run now (``"stall"`` or ``"cap"``) and why in words, or None.

        The stall rule is checked first: a run that stalls on its last allowed iteration stopped
        by the thesis's rule, not by the cap.
        """
        c = self.config
        if len(state.history) > c.stall_iterations:
            old, new = state.history[-1 - c.stall_iterations], state.history[-1]
            if abs(old - new) <= c.tolerance * max(1.0, abs(new)):
                return (
                    "stall",
                    f"best cost changed < {c.tolerance:g} (relative) over "
                    f"{c.stall_iterations} iterations",
                )
        if state.iteration >= c.max_iterations:
            return "cap", f"iteration cap ({c.max_iterations})"
        return None

    def stop_reason(self, state: SwarmState) -> str | None:
        """Why to stop now in words, or None."""
        rule = self.stop_rule(state)
        return None if rule is None else rule[1]

    def run(
        self,
        objective: SwarmObjective,
        checkpoint: str | os.PathLike | None = None,
        progress: Callable[[SwarmState], None] | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> PsoResult:
        """Iterate until the stop rule; resume from ``checkpoint`` if there, keep it current.

        The state's ``elapsed_s`` adds this run's wall time (``clock``) to what the checkpoint
        had, so a search resumed over several sessions reports its whole time.
        """
        started = clock()
        if checkpoint is not None and Path(checkpoint).exists():
            state = SwarmState.load(checkpoint)
            if state.positions.shape != (self.size, len(self.lower)):
                raise ValueError(
                    f"checkpoint {checkpoint} holds a swarm of shape {state.positions.shape}, "
                    f"this run needs {(self.size, len(self.lower))}"
                )
        else:
            state = self.start(objective)
            state.elapsed_s = clock() - started
            if checkpoint is not None:
                state.save(checkpoint)
        before, resumed_at = state.elapsed_s, clock()
        if progress:
            progress(state)
        while (rule := self.stop_rule(state)) is None:
            state = self.iterate(state, objective)
            state.elapsed_s = before + clock() - resumed_at
            if checkpoint is not None:
                state.save(checkpoint)
            if progress:
                progress(state)
        stopped_by, reason = rule
        return PsoResult(
            state.best,
            state.best_cost,
            state.iteration,
            reason,
            state.history,
            stopped_by,
            state.elapsed_s,
            tuple(state.start_costs),
        )

    def _keep_inside(
        self, positions: np.ndarray, velocities: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Bring positions that left the box back (``config.boundary``)."""
        low, high = self.lower, self.upper
        if self.config.boundary == "periodic":
            return low + np.mod(positions - low, high - low), velocities
        below, above = positions < low, positions > high
        if self.config.boundary == "clip":
            return np.clip(positions, low, high), np.where(below | above, 0.0, velocities)
        positions = np.where(
            below, 2.0 * low - positions, np.where(above, 2.0 * high - positions, positions)
        )
        velocities = np.where(below | above, -velocities, velocities)
        return np.clip(positions, low, high), velocities

    @staticmethod
    def _evaluate(objective: SwarmObjective, positions: np.ndarray) -> np.ndarray:
        costs = np.asarray(objective(positions), dtype=float).reshape(-1)
        if costs.shape != (len(positions),):
            raise ValueError(
                f"the objective returned {costs.shape} costs for {len(positions)} particles"
            )
        return np.where(np.isfinite(costs), costs, math.inf)
