"""From a recorded bag to ``summary.json``, ``report.md`` and figures (thesis figs. 6.9-6.12). ROS-free.

Everything is computed from the bag (header stamps, not receive times), so ``slung report BAG``
rebuilds exactly what ``slung run`` wrote.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import json
import math
import pathlib
from typing import Any

import numpy as np

from slung_model.rotations import euler_from_quaternion, rotation_matrices
from slung_tuning.objective import chattering

from .bagio import read_bag
from .metrics import TABLE_7_1, attitude_sse, enu_z_to_thesis_z, step_metrics

AXES = ("x", "y", "z")


def _stamp(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _rpy(q: np.ndarray) -> np.ndarray:
    """(N, 3) roll, pitch, yaw of (N, 4) quaternions (the controller's own conversion)."""
    return np.stack(euler_from_quaternion(*np.asarray(q, dtype=float).T), axis=1)


@dataclass
class RunSeries:
    """Time series extracted from a bag."""

    t: np.ndarray
    drone: np.ndarray
    payload: np.ndarray
    rpy: np.ndarray
    swing: np.ndarray
    tension: np.ndarray
    slack: np.ndarray
    quaternion: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    setpoints: list[tuple[float, np.ndarray]] = field(default_factory=list)
    diagnostics: dict[str, dict[str, str]] = field(default_factory=dict)
    metadata: dict[str, str] = field(default_factory=dict)
    detections: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # stamp, log time, valid, x, y, z
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))    # drone v (3), payload v (3)
    estimates: list = field(default_factory=list)                              # (stamp, x, P, rel, rel_cov)
    torque: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))       # stamp, τx, τy, τz (wrench_cmd)

    def truth_state(self, t: np.ndarray) -> np.ndarray:
        """The EKF's state vector (eq. 4.28) of the truth at times ``t``."""
        def lerp(values):
            return np.stack([np.interp(t, self.t, values[:, i]) for i in range(values.shape[1])], axis=1)
        d, p, v = lerp(self.drone), lerp(self.payload), lerp(self.velocity)
        return np.column_stack([d, p[:, :2], v[:, :3], v[:, 3:5]])

    def payload_in_base_link(self, t: np.ndarray) -> np.ndarray:
        """True payload − drone, expressed in base_link, at times ``t`` (interpolated)."""
        def lerp(values):
            return np.stack([np.interp(t, self.t, values[:, i]) for i in range(values.shape[1])], axis=1)
        rel = lerp(self.payload - self.drone)
        q = lerp(self.quaternion)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return np.einsum("nji,nj->ni", rotation_matrices(q), rel)

    def setpoint_at(self, t: np.ndarray) -> np.ndarray:
        """Setpoint (x, y, z) holding at each time of ``t``."""
        times = np.array([s[0] for s in self.setpoints])
        values = np.array([s[1] for s in self.setpoints])
        index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        return values[index]


def load_series(bag: str | pathlib.Path) -> RunSeries:
    """Read the state, setpoints and last diagnostics of every node from ``bag``."""
    rows, setpoints, diagnostics, detections, estimates, torques = [], {}, {}, [], [], []
    for item in read_bag(bag, None):
        m = item.msg
        if item.msgtype == "geometry_msgs/msg/WrenchStamped":
            tq = m.wrench.torque
            torques.append((_stamp(m.header), tq.x, tq.y, tq.z))
            continue
        if item.msgtype == "slung_msgs/msg/SlungEstimate":
            r = m.payload_relative
            estimates.append((_stamp(m.header), np.array(m.state), np.array(m.covariance).reshape(10, 10),
                              np.array([r.x, r.y, r.z]), np.array(m.payload_relative_covariance).reshape(3, 3)))
            continue
        if item.msgtype == "slung_msgs/msg/PayloadDetection":
            c = m.centroid
            detections.append((_stamp(m.header), item.log_time_ns * 1e-9, float(m.valid), c.x, c.y, c.z))
            continue
        if item.msgtype == "slung_msgs/msg/SlungState":
            o = m.drone_orientation
            rows.append((_stamp(m.header), m.drone_position.x, m.drone_position.y, m.drone_position.z,
                         m.payload_position.x, m.payload_position.y, m.payload_position.z, o.w, o.x, o.y, o.z,
                         m.swing_angle, m.cable_tension, float(m.cable_slack),
                         m.drone_velocity.x, m.drone_velocity.y, m.drone_velocity.z,
                         m.payload_velocity.x, m.payload_velocity.y, m.payload_velocity.z))
        elif item.topic.endswith("slung/setpoint"):
            p = m.pose.position
            setpoints[_stamp(m.header)] = np.array([p.x, p.y, p.z])
        elif item.msgtype == "diagnostic_msgs/msg/DiagnosticArray":
            for status in m.status:
                diagnostics[status.name.rsplit("/", 1)[-1]] = {kv.key: kv.value for kv in status.values}
    if not rows:
        raise ValueError(f"{bag}: no slung_msgs/msg/SlungState messages: not a slung run")
    data = np.array(sorted(rows))
    _, unique = np.unique(data[:, 0], return_index=True)
    data = data[unique]
    return RunSeries(t=data[:, 0], drone=data[:, 1:4], payload=data[:, 4:7], rpy=_rpy(data[:, 7:11]),
                     swing=data[:, 11], tension=data[:, 12], slack=data[:, 13] > 0.5, quaternion=data[:, 7:11],
                     setpoints=sorted(setpoints.items()), diagnostics=diagnostics, metadata=_bag_metadata(bag),
                     detections=np.array(sorted(detections)) if detections else np.zeros((0, 6)),
                     velocity=data[:, 14:20], estimates=sorted(estimates, key=lambda e: e[0]),
                     torque=np.array(sorted(torques)) if torques else np.zeros((0, 4)))


def chattering_summary(series: RunSeries, torque_limit: float = 1.0) -> dict[str, Any] | None:
    """Total variation per second of the recorded torque commands and their share at the limit."""
    if len(series.torque) < 3:
        return None
    dt = float(np.median(np.diff(series.torque[:, 0])))
    c = chattering(series.torque[:, 1:4], dt, torque_limit)
    names = ("roll", "pitch", "yaw")
    return {"torque_total_variation_per_s": dict(zip(names, c["torque_total_variation_per_s"])),
            "torque_at_limit_share": dict(zip(names, c["torque_at_limit_share"])), "torque_limit_nm": torque_limit}


def estimation_summary(series: RunSeries) -> dict[str, Any]:
    """RMS and max error of the payload relative position and of the drone, and NEES consistency."""
    from scipy.stats import chi2

    empty = {"payload_rel_rms_m": None, "payload_rel_max_m": None, "drone_rms_m": None, "nees_in_95_pct": None}
    est = [e for e in series.estimates if series.t[0] <= e[0] <= series.t[-1]]
    if not est:
        return empty
    t = np.array([e[0] for e in est])
    truth = series.truth_state(t)
    rel_true = np.stack([np.interp(t, series.t, (series.payload - series.drone)[:, i]) for i in range(3)], axis=1)
    rel_err = np.array([e[3] for e in est]) - rel_true
    drone_err = np.array([e[1][:3] for e in est]) - truth[:, :3]
    nees = np.array([(e[1] - x) @ np.linalg.solve(e[2], e[1] - x) for e, x in zip(est, truth)])
    axes = lambda v: {axis: float(v[i]) for i, axis in enumerate(AXES)}  # noqa: E731
    return {"payload_rel_rms_m": axes(np.sqrt(np.mean(rel_err ** 2, axis=0))),
            "payload_rel_max_m": axes(np.max(np.abs(rel_err), axis=0)),
            "drone_rms_m": axes(np.sqrt(np.mean(drone_err ** 2, axis=0))),
            "nees_in_95_pct": float(100.0 * np.mean(nees <= chi2.ppf(0.95, 10))),
            "estimates": int(len(est))}


def tracker_summary(series: RunSeries) -> dict[str, Any]:
    """Frames, validity, latency and the centroid error (detection − truth, base_link) per axis."""
    det = series.detections
    if len(det) == 0:
        return {"frames": None, "valid": None, "invalid": None, "mean_latency_ms": None, "centroid_error": None}
    valid = det[det[:, 2] > 0.5]
    inside = valid[(valid[:, 0] >= series.t[0]) & (valid[:, 0] <= series.t[-1])]
    errors = inside[:, 3:6] - series.payload_in_base_link(inside[:, 0]) if len(inside) else np.zeros((0, 3))
    from scipy.stats import skew

    stats = {axis: {"mean_m": float(np.mean(errors[:, i])), "var_m2": float(np.var(errors[:, i])),
                    "std_m": float(np.std(errors[:, i])),
                    "skewness": float(skew(errors[:, i])) if len(errors) > 2 else None}
             for i, axis in enumerate(AXES)} if len(errors) else None
    return {"frames": int(len(det)), "valid": int(len(valid)), "invalid": int(len(det) - len(valid)),
            "mean_latency_ms": float(np.mean(det[:, 1] - det[:, 0]) * 1e3), "centroid_error": stats}


def _bag_metadata(bag) -> dict[str, str]:
    import yaml

    path = pathlib.Path(bag) / "metadata.yaml"
    if not path.exists():
        return {}
    info = yaml.safe_load(path.read_text()).get("rosbag2_bagfile_information", {})
    return dict(info.get("custom_data") or {})


def payload_steps(series: RunSeries, step_time: float) -> dict[str, tuple[float, float, float] | None]:
    """(initial, target, step time) of the payload per axis, from the setpoint schedule."""
    cable = float(np.median(np.linalg.norm(series.payload - series.drone, axis=1)))
    steps: dict[str, tuple[float, float, float] | None] = {axis: None for axis in AXES}
    if not series.setpoints:        # no trajectory (the pendulum rig): no step response
        return steps
    final = series.setpoints[-1][1]
    for i, axis in enumerate(AXES):
        target = final[i] - (cable if axis == "z" else 0.0)
        initial = series.payload[0, i]
        if abs(target - initial) < 1e-3:
            steps[axis] = None
            continue
        changes = [t for (t, v), (_, prev) in zip(series.setpoints[1:], series.setpoints[:-1]) if v[i] != prev[i]]
        start = changes[-1] if changes else (series.setpoints[0][0] if series.setpoints else step_time)
        steps[axis] = (initial, target, start)
    return steps


def summarize(series: RunSeries, step_time: float = 5.0, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``summary.json`` mapping (DESIGN.md §6 keys)."""
    meta = series.metadata
    plant = series.diagnostics.get("plant", {})
    payload = {}
    for axis, step in payload_steps(series, step_time).items():
        payload[axis] = {"settling_time_s": None, "overshoot_pct": None, "steady_state_error_m": None}
        if step is not None and series.t[-1] > step[2]:
            payload[axis] = step_metrics(series.t, series.payload[:, AXES.index(axis)], *step).as_dict()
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
        "attitude_sse": {name: attitude_sse(series.rpy[:, i], rate) for i, name in enumerate(("roll", "pitch", "yaw"))},
        "estimation": estimation_summary(series),
        "tracker": tracker_summary(series),
        "chattering": chattering_summary(series),
        "cable_slack_events": slack_events,
        "cable_slack_steps": int(plant["cable_slack_steps"]) if "cable_slack_steps" in plant else None,
        "min_cable_tension_n": float(np.min(series.tension)),
        "seed": int(meta["seed"]) if "seed" in meta else None,
        "bag": meta.get("bag"),
    }
    summary.update(extra or {})
    return summary


def write_summary(path: pathlib.Path, summary: dict) -> None:
    """JSON with NaN turned into null."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        return v
    path.write_text(json.dumps(clean(summary), indent=2, sort_keys=False) + "\n")


# Figures and report --------------------------------------------------------------------------

def plot_run(series: RunSeries, out: pathlib.Path, label: str, step_time: float) -> list[pathlib.Path]:
    """Thesis figs. 6.9 (drone position), 6.10/6.11 (payload x/y with the 2 % band), 6.12 (swing)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    files = []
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
    files.append(_save(fig, out / "drone_position.png"))
    files += plot_tracking(series, out, label, plt)
    files += plot_estimation(series, out, label, plt)
    steps = payload_steps(series, step_time)
    for i, axis in enumerate(("x", "y")):
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(series.t, series.payload[:, i], label=f"payload {axis}")
        if steps[axis]:
            initial, target, start = steps[axis]
            band = 0.02 * abs(target - initial)
            ax.axhspan(target - band, target + band, color="g", alpha=0.2, label="2 % band")
            ax.axvline(start, color="k", lw=0.5)
        ax.set_xlabel("sim time [s]"), ax.set_ylabel(f"payload {axis} [m] (map)"), ax.grid(True), ax.legend()
        ax.set_title(f"Payload {axis} ({label}), cf. thesis fig. {'6.10' if axis == 'x' else '6.11'}")
        files.append(_save(fig, out / f"payload_{axis}.png"))
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(series.t, np.degrees(series.swing))
    ax.set_xlabel("sim time [s]"), ax.set_ylabel("swing angle [deg]"), ax.grid(True)
    ax.set_title(f"Payload swing ({label}), cf. thesis fig. 6.12")
    files.append(_save(fig, out / "swing_angle.png"))
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(series.t, enu_z_to_thesis_z(series.drone[:, 2]), label="drone z")
    ax.plot(series.t, enu_z_to_thesis_z(series.payload[:, 2]), label="payload z")
    ax.set_xlabel("sim time [s]"), ax.set_ylabel("z [m], positive DOWN (thesis convention)"), ax.grid(True)
    ax.legend(), ax.set_title(f"Heights in the thesis's z-down convention ({label})")
    files.append(_save(fig, out / "z_thesis_convention.png"))
    return files


def plot_tracking(series: RunSeries, out: pathlib.Path, label: str, plt) -> list[pathlib.Path]:
    """Thesis figs. 4.8-4.10: LiDAR centroid against the truth, per axis, in base_link."""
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
    fig.suptitle(f"Payload relative to the drone: LiDAR vs truth ({label}), cf. thesis figs. 4.8-4.10")
    return [_save(fig, out / "lidar_centroid.png")]


def _save(fig, path: pathlib.Path) -> pathlib.Path:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def _fmt(value, unit="", digits=2) -> str:
    if value is None:
        return "—"
    return f"{value:.{digits}f}{unit}"


#: Table 4.1 (measured LiDAR centroid error of the pendulum rig).
TABLE_4_1 = {"x": {"mean_m": 5.78e-4, "var_m2": 8.08e-5}, "y": {"mean_m": 4.3e-8, "var_m2": 9.49e-6}}


def tracker_table(tracker: dict) -> list[str]:
    """Centroid error statistics beside Table 4.1 (empty when no tracker ran)."""
    errors = tracker.get("centroid_error")
    if not errors:
        return []
    lines = [f"LiDAR tracker: {tracker['frames']} scans, {tracker['valid']} valid, {tracker['invalid']} invalid, "
             f"mean latency {tracker['mean_latency_ms']:.1f} ms (sim time, payload hits to detection).", "",
             "| centroid error (base_link) | mean [m] | variance [m²] | std [mm] | skewness | thesis Table 4.1 mean / variance |",
             "|---|---|---|---|---|---|"]
    for axis in AXES:
        e = errors[axis]
        ref = TABLE_4_1.get(axis)
        ref_text = f"{ref['mean_m']:.3g} / {ref['var_m2']:.3g}" if ref else "—"
        skew_text = f"{e['skewness']:.2f}" if e["skewness"] is not None else "—"
        lines.append(f"| {axis} | {e['mean_m']:.2e} | {e['var_m2']:.2e} | {e['std_m'] * 1e3:.1f} | {skew_text} | {ref_text} |")
    return lines + [""]


#: Hypothesis H1 (thesis §4.5): ±1σ bounds of the EKF error.
H1_BOUNDS_M = {"payload_rel": {"x": 0.020, "y": 0.017, "z": 0.005}, "drone": 0.008}


def estimation_table(estimation: dict) -> list[str]:
    """EKF accuracy beside hypothesis H1."""
    rms = estimation.get("payload_rel_rms_m")
    if not rms:
        return []
    mx, drone = estimation["payload_rel_max_m"], estimation["drone_rms_m"]
    lines = [f"EKF: {estimation['estimates']} estimates; NEES inside its 95 % bound for "
             f"{estimation['nees_in_95_pct']:.1f} % of them.", "",
             "| EKF error | RMS [cm] | max [cm] | thesis H1 ±1σ bound [cm] |", "|---|---|---|---|"]
    for axis in AXES:
        lines.append(f"| payload − drone {axis} | {rms[axis] * 100:.2f} | {mx[axis] * 100:.2f} | "
                     f"{H1_BOUNDS_M['payload_rel'][axis] * 100:.1f} |")
    lines.append(f"| drone x / y / z | {drone['x'] * 100:.2f} / {drone['y'] * 100:.2f} / {drone['z'] * 100:.2f} | | "
                 f"{H1_BOUNDS_M['drone'] * 100:.1f} |")
    return lines + [""]


def plot_estimation(series: RunSeries, out: pathlib.Path, label: str, plt) -> list[pathlib.Path]:
    """Thesis figs. 4.21-4.24: EKF errors with their ±1σ bounds."""
    est = [e for e in series.estimates if series.t[0] <= e[0] <= series.t[-1]]
    if not est:
        return []
    t = np.array([e[0] for e in est])
    rel_true = np.stack([np.interp(t, series.t, (series.payload - series.drone)[:, i]) for i in range(3)], axis=1)
    err = np.array([e[3] for e in est]) - rel_true
    sigma = np.sqrt(np.array([np.diag(e[4]) for e in est]))
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, axis in enumerate(AXES):
        axes[i].plot(t, err[:, i] * 100, lw=0.8, label="error")
        axes[i].plot(t, sigma[:, i] * 100, "k--", lw=0.8, label="±1σ")
        axes[i].plot(t, -sigma[:, i] * 100, "k--", lw=0.8)
        axes[i].set_ylabel(f"{axis} [cm]"), axes[i].grid(True)
    axes[0].legend(loc="upper right"), axes[-1].set_xlabel("sim time [s]")
    fig.suptitle(f"EKF payload − drone error with ±1σ ({label}), cf. thesis figs. 4.21-4.24")
    return [_save(fig, out / "ekf_error.png")]


def report_markdown(summary: dict, figures: list[pathlib.Path], notes: str = "") -> str:
    """``report.md``: our metrics side by side with Table 7.1, then the figures."""
    mode = summary.get("controller") or "?"
    ref = TABLE_7_1.get(mode, {})
    p = summary["payload"]
    rows = [
        ("payload x settling time (2 %)", _fmt(p["x"]["settling_time_s"], " s"), _fmt(ref.get("x", {}).get("settling_time_s"), " s")),
        ("payload x overshoot", _fmt(p["x"]["overshoot_pct"], " %"), _fmt(ref.get("x", {}).get("overshoot_pct"), " %")),
        ("payload y settling time (2 %)", _fmt(p["y"]["settling_time_s"], " s"), _fmt(ref.get("y", {}).get("settling_time_s"), " s")),
        ("payload y overshoot", _fmt(p["y"]["overshoot_pct"], " %"), _fmt(ref.get("y", {}).get("overshoot_pct"), " %")),
        ("payload x / y steady-state error", f"{_fmt(p['x']['steady_state_error_m'], ' m', 4)} / "
         f"{_fmt(p['y']['steady_state_error_m'], ' m', 4)}", _fmt(ref.get("steady_state_error_m"), " m")),
        ("payload z settling time (2 % of the climb)", _fmt(p["z"]["settling_time_s"], " s"), "—"),
        ("max swing", _fmt(summary["max_swing_deg"], "°", 1), _fmt(ref.get("max_swing_deg"), "°", 1)),
    ]
    lines = [f"# {summary.get('scenario')} — controller {mode.upper()}", "",
             f"Sim time {summary['sim_time_s']:.2f} s, wall {_fmt(summary['wall_time_s'], ' s')}, "
             f"real-time factor {_fmt(summary['real_time_factor'])}, missed lockstep steps "
             f"{summary['missed_steps']}, cable-slack events {summary['cable_slack_events']}, seed {summary.get('seed')}.",
             "", "| metric | this run | thesis Table 7.1 |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    sse = summary["attitude_sse"]
    lines += ["", f"Attitude SSE (Σ e² at 1 kHz, eqs. 6.50-6.52): roll {sse['roll']:.3g}, pitch {sse['pitch']:.3g}, "
              f"yaw {sse['yaw']:.3g} rad².", ""]
    lines += tracker_table(summary.get("tracker") or {})
    lines += estimation_table(summary.get("estimation") or {})
    if notes:
        lines += [notes, ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    return "\n".join(lines) + "\n"


DIFFERENCES_NOTE = """Why our numbers differ from Table 7.1 (read before comparing):
- The trajectory is our reconstruction of fig. 6.8 (only a figure in the thesis): take-off is a
  0.2 m climb from hover at 1.1 m, and the 1 m x/y steps come at t = 5 s.
- The plant is re-derived (mass-matrix Lagrangian, quaternion attitude); the thesis's printed
  equations mix sign conventions, so its simulated plant is not exactly reproducible.
- Sensors are noisy and delayed here (mocap σ 1 mm at 100 Hz with 10 ms delay, IMU noise); the
  thesis's tuning simulation had no sensor model.
- The D terms act on the measurement and the integrators only run within `integral_band` of the
  setpoint (anti-windup); with the literal laws (`controller.derivative_on=error`,
  `controller.integral_band=0`) the tiny Ki of Table 6.1 leaves a ~1 cm offset decaying over minutes."""
