"""``report.md`` of a run: our metrics beside the thesis's tables, then the figures."""

from __future__ import annotations

import pathlib

from slung_analysis.core.series import AXES
from slung_analysis.core.thesis import H1_BOUNDS_M, TABLE_4_1, TABLE_7_1


def _fmt(value, unit="", digits=2) -> str:
    if value is None:
        return "—"
    return f"{value:.{digits}f}{unit}"


def report_markdown(summary: dict, figures: list[pathlib.Path], notes: str = "") -> str:
    """Return ``report.md``: our metrics side by side with Table 7.1, then the figures."""
    mode = summary.get("controller") or "?"
    ref = TABLE_7_1.get(mode, {})
    p = summary["payload"]
    rows = [
        (
            "payload x settling time (2 %)",
            _fmt(p["x"]["settling_time_s"], " s"),
            _fmt(ref.get("x", {}).get("settling_time_s"), " s"),
        ),
        (
            "payload x overshoot",
            _fmt(p["x"]["overshoot_pct"], " %"),
            _fmt(ref.get("x", {}).get("overshoot_pct"), " %"),
        ),
        (
            "payload y settling time (2 %)",
            _fmt(p["y"]["settling_time_s"], " s"),
            _fmt(ref.get("y", {}).get("settling_time_s"), " s"),
        ),
        (
            "payload y overshoot",
            _fmt(p["y"]["overshoot_pct"], " %"),
            _fmt(ref.get("y", {}).get("overshoot_pct"), " %"),
        ),
        (
            "payload x / y steady-state error",
            f"{_fmt(p['x']['steady_state_error_m'], ' m', 4)} / "
            f"{_fmt(p['y']['steady_state_error_m'], ' m', 4)}",
            _fmt(ref.get("steady_state_error_m"), " m"),
        ),
        ("payload z settling time (2 % of the climb)", _fmt(p["z"]["settling_time_s"], " s"), "—"),
        (
            "max swing",
            _fmt(summary["max_swing_deg"], "°", 1),
            _fmt(ref.get("max_swing_deg"), "°", 1),
        ),
    ]
    lines = [
        f"# {summary.get('scenario')} — controller {mode.upper()}",
        "",
        *status_lines(summary),
        f"Sim time {summary['sim_time_s']:.2f} s, wall {_fmt(summary['wall_time_s'], ' s')}, "
        f"real-time factor {_fmt(summary['real_time_factor'])}, missed lockstep steps "
        f"{summary['missed_steps']}, cable-slack events {summary['cable_slack_events']}, seed "
        f"{summary.get('seed')}.",
        "",
    ]
    survey = summary.get("survey")
    if survey and survey["lines"]:
        lines += survey_table(survey)
        lines += buried_table(summary.get("buried_pipes"))
    else:
        lines += ["| metric | this run | thesis Table 7.1 |", "|---|---|---|"]
        lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    sse = summary["attitude_sse"]
    lines += [
        "",
        f"Attitude SSE (Σ e² at 1 kHz, eqs. 6.50-6.52): roll {sse['roll']:.3g}, pitch "
        f"{sse['pitch']:.3g}, "
        f"yaw {sse['yaw']:.3g} rad².",
        "",
    ]
    lines += objective_lines(summary.get("objective"))
    lines += ground_lines(summary)
    lines += tracker_table(summary.get("tracker") or {})
    lines += estimation_table(summary.get("estimation") or {})
    if notes:
        lines += [notes, ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    return "\n".join(lines) + "\n"


def buried_table(pipes: list[dict] | None) -> list[str]:
    """Return the buried pipes where they lie (empty without any)."""
    if not pipes:
        return []
    lines = [
        "Buried pipes (the scenario's subsurface; `slung survey radargram` images them):",
        "",
        "| pipe | map x, y | WGS-84 | axis depth | crown depth | radius | material | crossed "
        "by lines (m along) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for number, p in enumerate(pipes, start=1):
        crossed = ", ".join(f"{k}: {v:.2f}" for k, v in p["crossings_along_m"].items()) or "none"
        lines.append(
            f"| {number} | {p['x_m']:.2f}, {p['y_m']:.2f} m | {p['latitude_deg']:.7f}, "
            f"{p['longitude_deg']:.7f} | {p['axis_depth_m']:.2f} m | {p['crown_depth_m']:.2f} m "
            f"| {p['radius_m']:.3f} m | {p['material']} | {crossed} |"
        )
    return [*lines, ""]


def survey_table(survey: dict) -> list[str]:
    """Return the survey's lines as flown by the antenna: cross-track distance and coverage."""
    lines = [
        f"Survey: {survey['lines']} lines; the antenna (the payload box, true) "
        f"{_fmt(100 * survey['cross_track_rms_m'], ' cm', 1)} RMS off its lines "
        f"(largest {_fmt(100 * survey['cross_track_max_m'], ' cm', 1)}), coverage "
        f"{_fmt(survey['coverage_pct'], ' %', 0)}.",
        "",
        "| line | cross-track RMS | cross-track max | coverage |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {line['number']} | {100 * line['cross_track_rms_m']:.1f} cm | "
        f"{100 * line['cross_track_max_m']:.1f} cm | {line['coverage_pct']:.0f} % |"
        for line in survey["per_line"]
    ]
    return [*lines, ""]


def objective_lines(objective: dict | None) -> list[str]:
    """Return the flight's eq. 6.46 cost, the tuner's objective (empty where it is undefined)."""
    if not objective:
        return []
    return [
        f"Tuning objective (eq. 6.46, what `slung tune` minimizes): {objective['cost']:.4f}, "
        f"from the states at {objective['sample_rate_hz']:g} Hz.",
        "",
    ]


def tracker_table(tracker: dict) -> list[str]:
    """Return the centroid error statistics beside Table 4.1 (empty when no tracker ran)."""
    errors = tracker.get("centroid_error")
    if not errors:
        return []
    latency = (
        f", processing {tracker['mean_latency_ms']:.2f} ms per scan on average "
        f"({tracker['max_latency_ms']:.2f} ms at most; wall clock)"
        if tracker.get("mean_latency_ms") is not None
        else ""
    )
    lines = [
        f"LiDAR tracker: {tracker['frames']} scans, {tracker['valid']} valid, "
        f"{tracker['invalid']} invalid{latency}.",
        "",
        "| centroid error (base_link) | mean [m] | variance [m²] | std [mm] | skewness | thesis "
        "Table 4.1 mean / variance |",
        "|---|---|---|---|---|---|",
    ]
    for axis in AXES:
        e = errors[axis]
        ref = TABLE_4_1.get(axis)
        ref_text = f"{ref['mean_m']:.3g} / {ref['var_m2']:.3g}" if ref else "—"
        skew_text = f"{e['skewness']:.2f}" if e["skewness"] is not None else "—"
        lines.append(
            f"| {axis} | {e['mean_m']:.2e} | {e['var_m2']:.2e} | {e['std_m'] * 1e3:.1f} | "
            f"{skew_text} | {ref_text} |"
        )
    return lines + [""]


def estimation_table(estimation: dict) -> list[str]:
    """Return the EKF accuracy beside hypothesis H1."""
    rms = estimation.get("payload_rel_rms_m")
    if not rms:
        return []
    mx, drone = estimation["payload_rel_max_m"], estimation["drone_rms_m"]
    lines = [
        f"EKF: {estimation['estimates']} estimates; NEES inside its 95 % bound for "
        f"{estimation['nees_in_95_pct']:.1f} % of them.",
        "",
        "| EKF error | RMS [cm] | max [cm] | thesis H1 ±1σ bound [cm] |",
        "|---|---|---|---|",
    ]
    for axis in AXES:
        lines.append(
            f"| payload − drone {axis} | {rms[axis] * 100:.2f} | {mx[axis] * 100:.2f} | "
            f"{H1_BOUNDS_M['payload_rel'][axis] * 100:.1f} |"
        )
    lines.append(
        f"| drone x / y / z | {drone['x'] * 100:.2f} / {drone['y'] * 100:.2f} / "
        f"{drone['z'] * 100:.2f} | | "
        f"{H1_BOUNDS_M['drone'] * 100:.1f} |"
    )
    return lines + [""] + cable_model_table(estimation.get("by_cable_model") or {})


def cable_model_table(models: dict) -> list[str]:
    """Return the spans in which the EKF ran each cable model (empty if only taut)."""
    if set(models) <= {"taut"}:
        return []
    lines = [
        "The EKF left its taut-cable model (slack cable, payload resting on the ground):",
        "",
        "| model | estimates | spans [s] | payload − drone RMS x / y / z [cm] | NEES inside "
        "95 % |",
        "|---|---|---|---|---|",
    ]
    for model, m in models.items():
        spans = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in m["spans"][:6])
        more = f" (+{len(m['spans']) - 6})" if len(m["spans"]) > 6 else ""
        rms = m["payload_rel_rms_m"]
        lines.append(
            f"| {model} | {m['estimates']} | {spans}{more} | {rms['x'] * 100:.2f} / "
            f"{rms['y'] * 100:.2f} / {rms['z'] * 100:.2f} | {m['nees_in_95_pct']:.1f} % |"
        )
    return lines + [""]


def status_lines(summary: dict) -> list[str]:
    """Return how the run ended, loudly when it did not complete."""
    status = summary.get("status")
    if status in (None, "completed"):
        return []
    detail = summary.get("status_detail") or ""
    return [f"**The run ended early: {status}** ({detail}). Its metrics cover what was flown.", ""]


def ground_lines(summary: dict) -> list[str]:
    """Return the payload's clearance, ground strikes and the georeferencing error."""
    ground = summary.get("ground")
    if not ground:
        return []
    lines = [
        f"Payload box above the ground: min {ground['payload_clearance_min_m']:.3f} m, mean "
        f"{ground['payload_clearance_mean_m']:.3f} m; ground strikes {ground['ground_strikes']}, "
        f"{ground['ground_contact_s']:.2f} s on the ground.",
        "",
    ]
    geo = summary.get("georeferencing")
    if geo:
        rms = geo["rms_m"]
        lines += [
            f"Georeferencing (EKF payload position in map − truth, {geo['estimates']} estimates "
            f"after the start): RMS x / y / z {rms['x'] * 100:.2f} / {rms['y'] * 100:.2f} / "
            f"{rms['z'] * 100:.2f} cm, largest horizontal {geo['max_horizontal_m'] * 100:.2f} cm.",
            "",
        ]
    follow = summary.get("terrain_following")
    if follow:
        lines += [
            "Terrain following (the antenna, the box's bottom, above the ground under it, true): "
            f"RMS error {follow['antenna_height_rms_error_m'] * 100:.2f} cm, largest "
            f"{follow['antenna_height_max_error_m'] * 100:.2f} cm, lowest "
            f"{follow['antenna_height_min_m']:.3f} m.",
            "",
        ]
        if "ground_height_rms_error_m" in follow:
            lines += [
                f"Sensed ground ({follow['ground_readings']} readings): height RMS error "
                f"{follow['ground_height_rms_error_m'] * 1000:.1f} mm (mean σ "
                f"{follow['ground_height_sigma_mean_m'] * 1000:.1f} mm), antenna height RMS error "
                f"{follow['antenna_height_estimate_rms_error_m'] * 1000:.1f} mm.",
                "",
            ]
    return lines
