"""The ``summary.json`` of a run: step response, swing, attitude SSE, tracker, EKF, chattering.

ROS-free; computed from a ``RunSeries`` (``series.load_series``) only.
"""

from __future__ import annotations

import json
import math
import pathlib
from typing import Any

import numpy as np
from scipy.stats import chi2, skew

from slung_analysis.core.metrics import attitude_sse, step_metrics
from slung_analysis.core.series import AXES, EstimateSeries, RunSeries
from slung_bringup.core.configuration import node_values
from slung_control.core.config import TRAJECTORY_PARAMETERS, build_trajectory
from slung_control.core.trajectory import line_at, survey_lines_from_flat
from slung_model.dynamics import SlungParams
from slung_model.geodesy import Datum
from slung_model.subsurface import subsurface_from_dict
from slung_sim.core.config import PLANT_PARAMETERS, initial_state_of
from slung_tuning.objective import (
    FAILED_COST,
    StepTargets,
    chattering,
    flight_objective,
    step_targets,
)


def flight_targets(plant: dict[str, Any], trajectory: dict[str, Any]) -> StepTargets:
    """Return eq. 6.46's step targets of a run from its plant's and trajectory's parameters."""
    schedule = build_trajectory(node_values(trajectory, TRAJECTORY_PARAMETERS, "trajectory"))
    return step_targets(schedule, initial_state_of(plant), SlungParams.from_mapping(plant))


def objective_summary(series: RunSeries, failed: bool) -> dict[str, Any] | None:
    """Return eq. 6.46 of the flight, the number ``slung tune`` minimizes, or None.

    ``failed``: the plant left its model (``FAILED_COST``, as the tuner counts such a flight).
    None for a bag without its run's configuration or a schedule that does not step every
    axis (``StepObjective`` refuses it). Computed from the recorded states (``slung/state``):
    at the control rate (``plant.state_rate`` = ``control_rate``) it is the tuner's cost of the
    same flight; at the default 100 Hz the settling times have 10 ms resolution and the sums
    are scaled.
    """
    scenario, nodes = series.configuration.get("scenario"), series.configuration.get("nodes")
    if not scenario or not nodes or "plant" not in nodes or "trajectory" not in nodes:
        return None
    plant = node_values(nodes["plant"], PLANT_PARAMETERS, "plant")
    try:
        accumulator = flight_objective(
            flight_targets(plant, nodes["trajectory"]),
            float(scenario["duration"]),
            series.t,
            series.payload,
            series.quaternion,
            series.swing,
            1.0 / plant["control_rate"],
        )
    except ValueError:
        return None
    settling = accumulator.settling_times()
    return {
        "cost": FAILED_COST if failed else float(accumulator.cost()),
        "settling_time_s": [None if math.isnan(v) else float(v) for v in settling],
        "attitude_sse": [float(v) for v in accumulator.attitude_sse],
        "sample_rate_hz": round(1.0 / accumulator.dt, 6),
    }


def chattering_summary(series: RunSeries, torque_limit: float = 1.0) -> dict[str, Any] | None:
    """Return the torque commands' total variation per second and share at the limit.

    Only the commands the plant flew count, one per step (their stamp is the lockstep key): the
    controller also answers the run's final state, a command never applied, and may answer the
    first sample twice while the graph starts; whether those reach the bag is a race.
    """
    torque = series.torque[series.torque[:, 0] < series.t[-1]] if len(series.t) else series.torque
    torque = torque[np.unique(torque[:, 0], return_index=True)[1]]
    if len(torque) < 3:
        return None
    dt = float(np.median(np.diff(torque[:, 0])))
    c = chattering(torque[:, 1:4], dt, torque_limit)
    names = ("roll", "pitch", "yaw")
    return {
        "torque_total_variation_per_s": dict(zip(names, c["torque_total_variation_per_s"])),
        "torque_at_limit_share": dict(zip(names, c["torque_at_limit_share"])),
        "torque_limit_nm": torque_limit,
    }


#: The χ²(10) bound 95 % of a consistent 10-state filter's NEES stay inside.
NEES_BOUND_95 = float(chi2.ppf(0.95, 10))


def nees_inside_pct(nees: np.ndarray) -> float:
    """Return the share of NEES values inside the χ²(10) 95 % bound [%] (consistent: ~95)."""
    return float(100.0 * np.mean(nees <= NEES_BOUND_95))


def nees_values(est: EstimateSeries, series: RunSeries) -> np.ndarray:
    """Return eᵀ P⁻¹ e per estimate, e = estimate − the recorded truth at its stamp."""
    truth = series.truth_state(est.t)
    return np.array(
        [(x - xt) @ np.linalg.solve(P, x - xt) for x, P, xt in zip(est.x, est.P, truth)]
    )


def estimation_summary(series: RunSeries) -> dict[str, Any]:
    """Return the RMS and max errors of payload − drone and of the drone, and NEES consistency."""
    est: EstimateSeries = series.estimates.within(series.t[0], series.t[-1])
    if not len(est):
        return {
            "payload_rel_rms_m": None,
            "payload_rel_max_m": None,
            "drone_rms_m": None,
            "nees_in_95_pct": None,
        }
    truth = series.truth_state(est.t)
    rel_err = est.relative - series.relative_truth(est.t)
    drone_err = est.x[:, :3] - truth[:, :3]
    nees = nees_values(est, series)
    return {
        "payload_rel_rms_m": _per_axis(np.sqrt(np.mean(rel_err**2, axis=0))),
        "payload_rel_max_m": _per_axis(np.max(np.abs(rel_err), axis=0)),
        "drone_rms_m": _per_axis(np.sqrt(np.mean(drone_err**2, axis=0))),
        "nees_in_95_pct": nees_inside_pct(nees),
        "estimates": int(len(est)),
        "by_cable_model": cable_model_spans(est, rel_err, nees),
    }


def cable_model_spans(est: EstimateSeries, rel_err: np.ndarray, nees: np.ndarray) -> dict:
    """Return, per model the filter ran (taut, slack, resting), its spans and their figures.

    ``spans``: [start, end] [s] of each stretch of consecutive estimates of that model.
    """
    out = {}
    for model in dict.fromkeys(est.cable_model):
        chosen = est.cable_model == model
        starts = np.flatnonzero(chosen & ~np.r_[False, chosen[:-1]])
        ends = np.flatnonzero(chosen & ~np.r_[chosen[1:], False])
        out[str(model)] = {
            "estimates": int(np.count_nonzero(chosen)),
            "spans": [[float(est.t[a]), float(est.t[b])] for a, b in zip(starts, ends)],
            "payload_rel_rms_m": _per_axis(np.sqrt(np.mean(rel_err[chosen] ** 2, axis=0))),
            "nees_in_95_pct": nees_inside_pct(nees[chosen]),
        }
    return out


def _per_axis(values: np.ndarray) -> dict[str, float]:
    return {axis: float(values[i]) for i, axis in enumerate(AXES)}


def ground_summary(series: RunSeries) -> dict[str, Any]:
    """Return the payload box's clearance above the ground (min, mean) and its ground strikes.

    Clearance is the height of the box's bottom above the ground under it (the plant's height
    field); a strike is the box reaching it (within 1 mm) after having been off it;
    ``ground_contact_s`` is the time spent on it.
    """
    clearance = series.antenna_height()
    contact = clearance < 1e-3
    strikes = int(np.sum(contact[1:] & ~contact[:-1]))
    dt = float(np.median(np.diff(series.t))) if len(series.t) > 1 else 0.0
    return {
        "payload_clearance_min_m": float(np.min(clearance)),
        "payload_clearance_mean_m": float(np.mean(clearance)),
        "ground_strikes": strikes,
        "ground_contact_s": float(np.count_nonzero(contact) * dt),
    }


def terrain_following_summary(series: RunSeries, start: float) -> dict[str, Any] | None:
    """Return how well the antenna held its height above the ground, against the truth.

    For a controller flying ``height_reference: ground``, after ``start`` (the step time): the
    true antenna height (the box's bottom above the ground under it) against the setpoint's z,
    RMS and extremes; the EKF's ground readings against the plant's ground under them, and its
    antenna heights against the true ones at their stamps, with their mean σ.
    """
    controller = series.configuration.get("nodes", {}).get("controller", {})
    if controller.get("height_reference") != "ground":
        return None
    after = series.t >= start
    height = series.antenna_height()[after]
    error = height - series.setpoint_at(series.t[after])[:, 2]
    out = {
        "antenna_height_rms_error_m": float(np.sqrt(np.mean(error**2))),
        "antenna_height_max_error_m": float(np.max(np.abs(error))),
        "antenna_height_min_m": float(np.min(height)),
        "ground_readings": int(len(series.grounds)),
    }
    g = series.grounds[series.grounds[:, 0] >= start] if len(series.grounds) else series.grounds
    if len(g):
        truth = series.terrain().height_at(g[:, 1], g[:, 2])
        sensed = np.interp(g[:, 0], series.t, series.antenna_height())
        out.update(
            ground_height_rms_error_m=float(np.sqrt(np.mean((g[:, 3] - truth) ** 2))),
            ground_height_sigma_mean_m=float(np.mean(g[:, 4])),
            antenna_height_estimate_rms_error_m=float(np.sqrt(np.mean((g[:, 5] - sensed) ** 2))),
            antenna_height_sigma_mean_m=float(np.mean(g[:, 6])),
        )
    return out


def georeferencing_summary(series: RunSeries, start: float) -> dict[str, Any] | None:
    """Return the error of the EKF's payload position in map against the truth, after ``start``.

    What georeferences the radar data: drone estimate + estimated payload − drone, per axis RMS
    and the largest horizontal error.
    """
    est = series.estimates.within(max(series.t[0], start), series.t[-1])
    if not len(est):
        return None
    truth = np.stack([np.interp(est.t, series.t, series.payload[:, i]) for i in range(3)], axis=1)
    error = est.x[:, :3] + est.relative - truth
    return {
        "rms_m": _per_axis(np.sqrt(np.mean(error**2, axis=0))),
        "max_horizontal_m": float(np.max(np.hypot(error[:, 0], error[:, 1]))),
        "estimates": int(len(est)),
    }


def buried_summary(series: RunSeries) -> list[dict[str, Any]] | None:
    """Return the pipes the scenario buried, placed: map and WGS-84, depth, where lines cross.

    Each pipe's axis (``slung_model.subsurface``) at its (x, y), its crown's depth there, and
    for each survey line it crosses, the distance along the line. None without pipes.
    """
    subsurface = subsurface_from_dict(series.configuration.get("subsurface"))
    if not subsurface.pipes:
        return None
    terrain = series.terrain()
    datum = Datum(*series.plant_parameter("datum"))
    flat = series.configuration.get("nodes", {}).get("trajectory", {}).get("survey_lines", [])
    lines = survey_lines_from_flat(flat)
    placed = []
    for pipe in subsurface.pipes:
        axis = float(terrain.height_at(pipe.x, pipe.y)) - pipe.depth
        lat, lon, _ = datum.to_geodetic([pipe.x], [pipe.y], [axis])
        crossings = {}
        for line in lines:
            u = np.subtract(line.end, line.start) / line.length
            s = pipe.crossing(np.asarray(line.start, dtype=float), u)
            if s is not None and 0.0 <= s <= line.length:
                crossings[str(line.number)] = s
        placed.append(
            {
                "x_m": pipe.x,
                "y_m": pipe.y,
                "latitude_deg": float(lat[0]),
                "longitude_deg": float(lon[0]),
                "axis_height_m": axis,
                "axis_depth_m": pipe.depth,
                "crown_depth_m": pipe.depth - pipe.radius,
                "radius_m": pipe.radius,
                "heading_deg": pipe.heading,
                "material": pipe.material,
                "crossings_along_m": crossings,
            }
        )
    return placed


def survey_summary(series: RunSeries) -> dict[str, Any] | None:
    """Return how the antenna (the payload box, truth) flew the survey's lines, or None.

    For each line of ``trajectory.survey_lines``, over the states with the antenna on it
    (``trajectory.line_at``, what ``slung survey export`` writes traces of): the cross-track
    distance from the line (RMS, largest) and the coverage, the share of the line's length the
    antenna passed along it. None for a run without survey lines.
    """
    flat = series.configuration.get("nodes", {}).get("trajectory", {}).get("survey_lines", [])
    lines = survey_lines_from_flat(flat)
    if not lines:
        return None
    xy = series.payload[:, :2]
    numbers = line_at(lines, series.t, xy)
    per_line, errors = [], []
    for line in lines:
        on = numbers == line.number
        if not np.any(on):
            continue
        cross = line.cross_track(xy[on, 0], xy[on, 1])
        along = line.along_track(xy[on, 0], xy[on, 1])
        per_line.append(
            {
                "number": line.number,
                "cross_track_rms_m": float(np.sqrt(np.mean(cross**2))),
                "cross_track_max_m": float(np.max(np.abs(cross))),
                "coverage_pct": 100.0 * float(along.max() - along.min()) / line.length,
            }
        )
        errors.append(cross)
    if not per_line:
        return {"lines": 0, "per_line": []}
    every = np.concatenate(errors)
    return {
        "lines": len(per_line),
        "cross_track_rms_m": float(np.sqrt(np.mean(every**2))),
        "cross_track_max_m": float(np.max(np.abs(every))),
        "coverage_pct": float(np.mean([line["coverage_pct"] for line in per_line])),
        "per_line": per_line,
    }


def tracker_summary(series: RunSeries) -> dict[str, Any]:
    """Return frames, validity, the tracker's latency and centroid error (detection − truth).

    ``mean_latency_ms`` / ``max_latency_ms``: the tracker's own processing time per scan, wall
    clock, from its diagnostics (None if it published none). ``recording_lag_ms``: the mean sim
    time from a detection's stamp to its recording — the scan (~75 ms) and, in lockstep, how far
    the sensing chain ran behind the loop, which depends on the machine and the layout as the
    wall time does; it is no property of the tracker.
    """
    det = series.detections
    own = series.diagnostics.get("tracker", {})
    latency = {
        "mean_latency_ms": _float_or_none(own.get("mean_processing_ms")),
        "max_latency_ms": _float_or_none(own.get("max_processing_ms")),
    }
    if len(det) == 0:
        return {
            "frames": None,
            "valid": None,
            "invalid": None,
            **latency,
            "recording_lag_ms": None,
            "centroid_error": None,
        }
    valid = det[det[:, 2] > 0.5]
    inside = valid[(valid[:, 0] >= series.t[0]) & (valid[:, 0] <= series.t[-1])]
    errors = (
        inside[:, 3:6] - series.payload_in_base_link(inside[:, 0])
        if len(inside)
        else np.zeros((0, 3))
    )
    stats = (
        {
            axis: {
                "mean_m": float(np.mean(errors[:, i])),
                "var_m2": float(np.var(errors[:, i])),
                "std_m": float(np.std(errors[:, i])),
                "skewness": float(skew(errors[:, i])) if len(errors) > 2 else None,
            }
            for i, axis in enumerate(AXES)
        }
        if len(errors)
        else None
    )
    return {
        "frames": int(len(det)),
        "valid": int(len(valid)),
        "invalid": int(len(det) - len(valid)),
        **latency,
        "recording_lag_ms": float(np.mean(det[:, 1] - det[:, 0]) * 1e3),
        "centroid_error": stats,
    }


def _float_or_none(text: str | None) -> float | None:
    return float(text) if text not in (None, "") else None


def payload_steps(
    series: RunSeries, step_time: float
) -> dict[str, tuple[float, float, float] | None]:
    """Return (initial, target, step time) of the payload per axis, from the setpoint schedule."""
    cable = float(np.median(np.linalg.norm(series.payload - series.drone, axis=1)))
    steps: dict[str, tuple[float, float, float] | None] = {axis: None for axis in AXES}
    if not series.setpoints:  # no trajectory (the pendulum rig): no step response
        return steps
    final = series.setpoints[-1][1]
    for i, axis in enumerate(AXES):
        target = final[i] - (cable if axis == "z" else 0.0)
        initial = series.payload[0, i]
        if abs(target - initial) < 1e-3:
            steps[axis] = None
            continue
        changes = [
            t
            for (t, v), (_, prev) in zip(series.setpoints[1:], series.setpoints[:-1])
            if v[i] != prev[i]
        ]
        start = (
            changes[-1] if changes else (series.setpoints[0][0] if series.setpoints else step_time)
        )
        steps[axis] = (initial, target, start)
    return steps


def run_status(meta: dict, plant: dict, sim_time: float) -> dict[str, str | None]:
    """Return the run's ``status`` and ``status_detail``.

    The runner's word (a failed or recovered run) comes before the plant's last diagnostics.
    A run the runner says was interrupted is ``interrupted`` even when the plant's last
    diagnostics, sent as it stopped, did not reach the recorder (they still say ``running``).
    """
    status = meta.get("status") or plant.get("stop_reason")
    detail = meta.get("status_detail") or plant.get("stop_detail")
    if meta.get("interrupted") == "true" and status in (None, "running"):
        status = "interrupted"
        detail = (
            f"by a signal at t={sim_time:.3f} s, the last state recorded (the plant's last "
            "diagnostics were not)"
        )
    return {"status": status, "status_detail": detail}


def summarize(
    series: RunSeries, step_time: float = 5.0, extra: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Return the ``summary.json`` mapping (its keys are documented in docs/architecture.md)."""
    meta = series.metadata
    plant = series.diagnostics.get("plant", {})
    payload = {}
    for axis, step in payload_steps(series, step_time).items():
        payload[axis] = {
            "settling_time_s": None,
            "overshoot_pct": None,
            "steady_state_error_m": None,
        }
        if step is not None and series.t[-1] > step[2]:
            payload[axis] = step_metrics(
                series.t, series.payload[:, AXES.index(axis)], *step
            ).as_dict()
    rate = (len(series.t) - 1) / (series.t[-1] - series.t[0]) if len(series.t) > 1 else 1.0
    slack_events = int(np.sum(series.slack[1:] & ~series.slack[:-1]) + int(series.slack[0]))
    sim_time = float(series.t[-1])
    wall = float(meta["wall_time_s"]) if "wall_time_s" in meta else None
    summary = {
        "scenario": meta.get("scenario"),
        "controller": meta.get("controller"),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall else None,
        "missed_steps": int(plant["missed_steps"]) if "missed_steps" in plant else None,
        "payload": payload,
        "max_swing_deg": float(np.degrees(np.max(np.abs(series.swing)))),
        "attitude_sse": {
            name: attitude_sse(series.rpy[:, i], rate)
            for i, name in enumerate(("roll", "pitch", "yaw"))
        },
        "estimation": estimation_summary(series),
        "tracker": tracker_summary(series),
        "chattering": chattering_summary(series),
        "objective": objective_summary(
            series, plant.get("stop_reason") in ("model_error", "crashed")
        ),
        "cable_slack_events": slack_events,
        "ground": ground_summary(series),
        "terrain_following": terrain_following_summary(series, step_time),
        "georeferencing": georeferencing_summary(series, step_time),
        "survey": survey_summary(series),
        "buried_pipes": buried_summary(series),
        "cable_slack_steps": int(plant["cable_slack_steps"])
        if "cable_slack_steps" in plant
        else None,
        "min_cable_tension_n": float(np.min(series.tension)),
        "seed": int(meta["seed"]) if "seed" in meta else None,
        **run_status(meta, plant, sim_time),
        "interrupted": meta.get("interrupted") == "true" if "interrupted" in meta else None,
        "bag": meta.get("bag"),
    }
    summary.update(extra or {})
    return summary


def write_summary(path: pathlib.Path, summary: dict) -> None:
    """Write ``summary`` as JSON with NaN turned into null."""

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        return v

    path.write_text(json.dumps(clean(summary), indent=2, sort_keys=False) + "\n")
