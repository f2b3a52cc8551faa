"""The rows of ``slung compare`` flown through the ROS graph with the EKF in the loop.

Two controllers depend on what the core closed loop leaves out, the LiDAR → tracker → EKF
chain: the payload LQI (controller mode ``lqi``) steers on the EKF's payload estimate, and IO
with a ZVD shaper (``trajectory.shaper=zvd``, IO's tuned gains of the same seed) is compared
with them in the same flights. Every figure of these rows is read from a ``slung run`` bag:
one run per (row, condition, seed), the seed being the run's noise seed and the seed of its
gusts. The LQI is not tuned by the compare: its gains are the Riccati solution for its default
weights on the run's own parameters. Two reference rows fly the same scenarios: ``smc (graph)``,
SMC's tuned gains of the seed through the graph in the gusts (the drift the LQI is held
against, in the same gusts), and ``lqi (truth)``, the LQI fed the payload's true offset
through the ROS-free closed loop, under the same settings but the blackout (the core loop has
no LiDAR): the reference of "the estimate costs little". A flight whose directory already
holds its summary and the same settings is read, not flown again.

Conditions (those of the core loop, with the graph's own means, and one the core loop lacks):

- ``nominal``;
- ``delay_10ms``: the motion capture's delay 10 ms longer (``delayed``: 20 ms instead of 10,
  in the core loop as in the graph; the IMU is on board and not delayed), the lqi's
  ``pose_wait`` 10 ms longer with it so that it still takes each pose;
- ``gust``: the compare's Dryden gusts, drawn from the run's seed (the core loop's rows of IO,
  FO and SMC fly one draw for every seed);
- ``blackout``: no LiDAR return for 2 s from half a second after the step.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import json
import pathlib
from typing import Any

import numpy as np

from slung_analysis.core.metrics import hold_drift
from slung_analysis.core.series import stamp_seconds
from slung_bringup.core.bagio import read_bag
from slung_bringup.core.scenario import Scenario, load_scenario
from slung_experiments.graph_tasks import GraphJob, run_graph_jobs
from slung_experiments.tune import tuning_problem
from slung_sim.core.wind import WindConfig
from slung_tuning.tuning import TuningProblem

GRAPH_CONDITIONS = ("nominal", "delay_10ms", "gust", "blackout")
GRAPH_ROWS = ("lqi", "io+zvd")
#: Each row's conditions, and the tuned controller whose gains it flies (None: its own).
ROW_CONDITIONS = {"lqi": GRAPH_CONDITIONS, "io+zvd": GRAPH_CONDITIONS, "smc (graph)": ("gust",)}
ROW_GAINS = {"lqi": None, "io+zvd": "io", "smc (graph)": "smc"}
TRUTH_CONDITIONS = ("nominal", "delay_10ms", "gust")
JOB_FILE = "compare-job.json"
BLACKOUT_AFTER_STEP = (0.5, 2.5)  # [s] after the scenario's step_time
#: The lqi's EKF lag: below estimate_delay less a pose period (``check_estimate_loop``).
LQI_EKF_LAG = 0.03
FIRST_POSE_S = 0.1  # [s] the controller's failsafe until its first pose is not a trip
FEEDBACK_DELAY_S = 0.01  # [s] condition delay_10ms: the motion capture's extra delay


def wind_settings(wind: WindConfig) -> list[str]:
    """``--set`` of the plant's wind parameters for ``wind``."""
    fields = (
        "sigma_horizontal",
        "sigma_vertical",
        "length_scale",
        "airspeed",
        "drone_drag",
        "payload_drag",
    )
    return [f"plant.wind_{f}={getattr(wind, f)}" for f in fields]


def delayed(problem: TuningProblem) -> TuningProblem:
    """``problem`` with ``FEEDBACK_DELAY_S`` more transport delay on the motion capture.

    The flight tests' feedback delay (thesis §6.1.1: about 10 ms between the Vicon system and
    the flight controller); the onboard IMU is not delayed. The lqi's ``pose_wait`` (how long
    after its stamp a pose enters its filter) grows with it so that every pose is still taken.
    """
    sensors, controller = problem.sensors, problem.controller
    return replace(
        problem,
        sensors=replace(sensors, mocap_delay=round(sensors.mocap_delay + FEEDBACK_DELAY_S, 9)),
        controller=replace(
            controller, pose_wait=round(controller.pose_wait + FEEDBACK_DELAY_S, 9)
        ),
    )


def condition_settings(condition: str, scenario: Scenario, gust: WindConfig) -> list[str]:
    """``--set`` of one condition of a graph flight."""
    if condition == "nominal":
        return []
    if condition == "delay_10ms":
        slow = delayed(tuning_problem(scenario))
        return [
            f"plant.mocap_delay={slow.sensors.mocap_delay!r}",
            f"controller.pose_wait={slow.controller.pose_wait!r}",
        ]
    if condition == "gust":
        return wind_settings(gust)
    if condition == "blackout":
        start, end = (scenario.step_time + dt for dt in BLACKOUT_AFTER_STEP)
        return [f"vlp16.blackout=[{start},{end}]"]
    raise ValueError(f"unknown condition '{condition}', expected one of {GRAPH_CONDITIONS}")


def row_settings(row: str, gains: dict[str, float] | None) -> list[str]:
    """``--set`` that makes ``row`` out of the compare's scenario (``gains``: the tuned ones)."""
    if row not in ROW_GAINS:
        raise ValueError(f"unknown row '{row}', expected one of {tuple(ROW_GAINS)}")
    if row == "lqi":
        return ["controller.mode=lqi", f"ekf.lag={LQI_EKF_LAG}"]
    mode = ROW_GAINS[row]
    if gains is None:
        raise ValueError(f"row {row} flies {mode}'s tuned gains: tune {mode} in the same compare")
    sets = [f"controller.mode={mode}", *(f"controller.{k}={v!r}" for k, v in gains.items())]
    return sets + (["trajectory.shaper=zvd"] if row == "io+zvd" else [])


@dataclass(frozen=True)
class GraphFlight:
    """One flight of a graph row."""

    row: str
    condition: str
    seed: int

    def directory(self, out: pathlib.Path) -> pathlib.Path:
        """Where its ``slung run`` writes."""
        return out / f"graph-{self.row}-{self.condition}-seed{self.seed}"


def fly_graph_rows(
    scenario: Scenario,
    out: pathlib.Path,
    rows: tuple[str, ...],
    seeds: list[int],
    tuned: dict[str, dict[int, dict[str, float]]],
    gust: WindConfig,
    client,
    base_domain: int,
    overrides: tuple[str, ...] = (),
) -> list[dict[str, Any]]:
    """Fly every row under its conditions for every seed as Dask tasks; one entry per (row, seed).

    ``tuned``: the tuned gains per controller and seed. Each entry has ``conditions``: the
    figures per condition (``flight_figures``), or ``{"error": why}`` for a run that failed.
    """
    flights = [
        GraphFlight(row, condition, seed)
        for row in rows
        for seed in seeds
        for condition in ROW_CONDITIONS[row]
    ]
    jobs = [
        GraphJob(
            scenario.name,
            str(f.directory(out)),
            (
                *overrides,
                f"seed={f.seed}",
                *row_settings(f.row, tuned.get(ROW_GAINS[f.row] or "", {}).get(f.seed)),
                *condition_settings(f.condition, scenario, gust),
            ),
        )
        for f in flights
    ]
    summaries = flown_before(jobs)
    todo = [job for job, summary in zip(jobs, summaries) if summary is None]
    print(
        f"slung compare: {len(todo)} graph flights of {', '.join(rows)} "
        f"({len(jobs) - len(todo)} read from earlier runs)",
        flush=True,
    )
    fresh = iter(run_graph_jobs(client, todo, base_domain) if todo else [])
    summaries = [next(fresh) if s is None else s for s in summaries]
    for job, summary in zip(jobs, summaries):
        if "error" not in summary:
            (pathlib.Path(job.out) / JOB_FILE).write_text(json.dumps(list(job.overrides)))
    entries: dict[tuple[str, int], dict[str, Any]] = {}
    for f, summary in zip(flights, summaries):
        entry = entries.setdefault(
            (f.row, f.seed), {"controller": f.row, "seed": f.seed, "conditions": {}}
        )
        entry["conditions"][f.condition] = (
            summary
            if "error" in summary
            else flight_figures(f.directory(out) / "bag", summary, scenario)
        )
    return list(entries.values())


def flown_before(jobs: list[GraphJob]) -> list[dict[str, Any] | None]:
    """Return each job's summary its directory already holds with the same settings, or None."""
    found = []
    for job in jobs:
        out = pathlib.Path(job.out)
        try:
            same = json.loads((out / JOB_FILE).read_text()) == list(job.overrides)
            summary = json.loads((out / "summary.json").read_text()) if same else None
        except (OSError, ValueError):
            summary = None
        found.append(summary)
    return found


def flight_figures(bag: pathlib.Path, summary: dict[str, Any], scenario: Scenario) -> dict:
    """Return one ``slung run``'s compare figures: its summary's, the bag's drift, failsafe."""
    t, payload, failsafe = payload_track(bag)
    target = final_waypoint(scenario)
    p = summary["payload"]
    return {
        "settling_x_s": p["x"]["settling_time_s"],
        "settling_y_s": p["y"]["settling_time_s"],
        "overshoot_x_pct": p["x"]["overshoot_pct"],
        "overshoot_y_pct": p["y"]["overshoot_pct"],
        "max_swing_deg": summary["max_swing_deg"],
        "attitude_sse": float(sum(summary["attitude_sse"].values())),
        "payload_drift_m": hold_drift(t, payload[:, :2], target),
        "failsafe_status_msgs": failsafe,
        "real_time_factor": summary["real_time_factor"],
        "status": summary.get("status"),
    }


def payload_track(bag: pathlib.Path) -> tuple[np.ndarray, np.ndarray, int]:
    """Stamps and payload positions of the bag's state, and the controller's failsafe statuses.

    A status before ``FIRST_POSE_S`` is not counted: the controller is in failsafe until its
    first pose arrives, which is how every run starts.
    """
    t, payload = [], []
    for m in read_bag(bag, ["/slung/state"]):
        p = m.msg.payload_position
        t.append(stamp_seconds(m.msg.header))
        payload.append((p.x, p.y, p.z))
    failsafe = sum(
        1
        for m in read_bag(bag, ["/slung/controller/status"])
        if m.msg.failsafe and stamp_seconds(m.msg.header) > FIRST_POSE_S
    )
    return np.array(t), np.array(payload), failsafe


def final_waypoint(scenario: Scenario) -> np.ndarray:
    """Return the x, y of the trajectory's last waypoint: where the payload should hang."""
    waypoints = np.reshape(scenario.node_parameters("trajectory")["waypoints"], (-1, 4))
    return waypoints[-1, 1:3]


def truth_scenario(
    scenario: Scenario, seed: int, condition: str, gust: WindConfig, overrides: tuple[str, ...]
) -> Scenario:
    """``scenario`` as row lqi flies it under ``condition`` with ``seed``: for the core loop."""
    sets = [*overrides, f"seed={seed}", *row_settings("lqi", None)]
    return load_scenario(scenario.name, sets + condition_settings(condition, scenario, gust))
