"""``compare.md``: the comparison's report, section by section, from ``compare.json``."""

from __future__ import annotations

import math
from typing import Any

from slung_analysis.core.thesis import TABLE_7_1
from slung_control.core.gains import TABLE_6_1
from slung_experiments.compare_stats import CONDITIONS, HEADLINE, HOLD_WINDOW_S
from slung_model.parameters import default


def _fmt(v, digits=2, unit=""):
    return "—" if v is None else f"{v:.{digits}f}{unit}"


def _spread_cell(stats: dict[str, Any] | None, digits: int, scale: float = 1.0) -> str:
    """``median [min–max]``; a never-settled value shows as ``never``, a figure not flown ``—``."""
    if stats is None:
        return "—"

    def one(v):
        return "never" if v is None else f"{v * scale:.{digits}f}"

    if stats["n"] == 1:
        return one(stats["median"])
    return f"{one(stats['median'])} [{one(stats['min'])}–{one(stats['max'])}]"


HEADLINE_LABELS = {
    "cost": ("cost", 2),
    "settling_x_s": ("settling x [s]", 2),
    "settling_y_s": ("settling y [s]", 2),
    "overshoot_x_pct": ("overshoot x [%]", 1),
    "overshoot_y_pct": ("overshoot y [%]", 1),
    "max_swing_deg": ("max swing [°]", 1),
    "attitude_sse": ("attitude SSE", 2),
    "payload_drift_m": ("payload drift [cm]", 1),
}


def compare_markdown(summary: dict[str, Any], modes) -> str:
    """Return the comparison report (Markdown)."""
    sections = (
        _header_section,
        _tuning_section,
        _spread_section,
        _payload_section,
        _verdict_section,
        _gains_section,
        _table_7_1_section,
        _robustness_section,
        _chattering_section,
        _graph_section,
    )
    lines: list[str] = []
    for section in sections:
        lines += section(summary, modes)
    lines += [
        "Figures (representative seed per controller): `convergence.png` (every tuning), "
        "`drone_position.png` (figs. 6.9/6.17), `payload_x.png` (6.10/6.18), `payload_y.png` "
        "(6.11/6.19), `swing_angle.png` (6.12), `robustness_x.png`, `torque_roll.png` (6.23).",
        "",
    ]
    return "\n".join(lines)


def _representative(summary, mode) -> dict[str, Any]:
    seed = summary["representative_seed"][mode]
    return next(r for r in summary["runs"] if r["controller"] == mode and r["seed"] == seed)


def _header_section(summary, modes) -> list[str]:
    c, stall = summary["cluster"], summary["stall_rule"]
    return [
        f"# Controller comparison on `{summary['scenario']}`, seeds "
        f"{', '.join(map(str, summary['seeds']))}",
        "",
        "Produced by `slung compare` (see README); every number below comes from that run. "
        f"Each controller is tuned once per seed until the thesis's stall rule (best cost "
        f"changed < {stall['tolerance']:g} relative over {stall['iterations']} iterations) or "
        f"the safety cap of {summary['iterations_cap']} iterations. Wall time of this run "
        f"{summary['wall_time_s'] / 60:.1f} min on {c['workers']} Dask worker(s), "
        f"{c['threads']} thread(s) ({c['machine']}); a tuning's own wall time below includes the "
        "earlier runs its checkpoint was resumed from."
        + (
            f" This run tuned nothing: it flew the tunings of `{summary['tunings_from']}`."
            if summary.get("tunings_from")
            else ""
        ),
        "",
    ]


def _tuning_section(summary, modes) -> list[str]:
    lines = [
        "## Tuning runs (PSO, objective eq. 6.46)",
        "",
        "| controller | seed | iterations | stopped by | start cost | tuned cost | wall time |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary["runs"]:
        lines.append(
            f"| {r['controller'].upper()} | {r['seed']} | {r['iterations']} | {r['stopped_by']} "
            f"| {r['initial_cost']:.3f} | {r['cost']:.3f} | {r['wall_time_s'] / 60:.1f} min |"
        )
    return lines + [
        "",
        "The start gains (Table 6.1 for IO/FO, slung's hand-set SMC gains) are one particle of "
        "every initial swarm, so a tuned cost is never above its start cost.",
        "",
    ]


def _spread_section(summary, modes) -> list[str]:
    n = len(summary["seeds"])
    lines = [
        f"## Tuned controllers over {n} seed(s): median [min–max]",
        "",
        "| controller | condition | " + " | ".join(v[0] for v in HEADLINE_LABELS.values()) + " |",
        "|---|---|" + "---|" * len(HEADLINE_LABELS),
    ]
    for mode, conditions in summary["aggregate"].items():
        for condition, stats in conditions.items():
            cells = [
                _spread_cell(stats.get(k), d, 100.0 if k.endswith("_m") else 1.0)
                for k, (_, d) in HEADLINE_LABELS.items()
            ]
            lines.append(f"| {mode.upper()} | {condition} | " + " | ".join(cells) + " |")
    return lines + [
        "",
        "IO, FO, SMC and LQI (TRUTH) fly the core closed loop, LQI and IO+ZVD the ROS graph "
        "with the EKF (no tuner objective: cost —). The blackout touches only the graph rows: "
        "the core loop does not read the LiDAR. Payload drift: the payload's largest "
        f"horizontal distance from its target over the last {HOLD_WINDOW_S:.0f} s.",
        "",
    ]


def _payload_section(summary, modes) -> list[str]:
    """Return the LQI's targets against the tuned controllers, the truth and the physical bound."""
    agg = summary["aggregate"]
    if "lqi" not in agg or "lqi (truth)" not in agg:
        return []

    def med(mode, condition, key):
        stats = agg.get(mode, {}).get(condition, {}).get(key)
        return None if stats is None else stats["median"]

    lqi = {k: med("lqi", "nominal", k) for k in HEADLINE}
    tuned = [m for m in modes if m in agg]
    best = {
        k: min((med(m, "nominal", k) for m in tuned), key=lambda v: math.inf if v is None else v)
        for k in ("max_swing_deg", *SETTLING)
    }
    label = {k: HEADLINE_LABELS[k][0] for k in HEADLINE}
    rows = [  # (target, LQI's figure, limit, strictly below)
        ("nominal max swing ≤ 2.5°", lqi["max_swing_deg"], 2.5, False),
        *((f"nominal {label[k]} ≤ 4.0", lqi[k], 4.0, False) for k in SETTLING),
        *(
            (f"nominal {label[k]} below the best tuned controller's", lqi[k], best[k], True)
            for k in best
        ),
    ]
    reference = "smc (graph)" if "smc (graph)" in agg else "smc"
    smc_drift = med(reference, "gust", "payload_drift_m")
    if smc_drift is not None:
        gust_drift = med("lqi", "gust", "payload_drift_m")
        text = f"gust payload drift ≤ ½ {reference.upper()}'s [m]"
        rows.append((text, gust_drift, smc_drift / 2, False))
    blackout = med("lqi", "blackout", "max_swing_deg")
    if lqi["max_swing_deg"] is not None:
        limit = 2 * lqi["max_swing_deg"]
        rows.append(("blackout max swing ≤ 2 × nominal", blackout, limit, False))
    lines = [
        "## The payload LQI against its targets (medians over the seeds)",
        "",
        "| target | LQI | limit | holds |",
        "|---|---|---|---|",
    ]
    for text, value, limit, strict in rows:
        holds = target_holds(value, limit, strict)
        cells = ["never" if v is None else f"{v:.2f}" for v in (value, limit)]
        lines.append(f"| {text} | {cells[0]} | {cells[1]} | {'yes' if holds else 'no'} |")
    trips = [
        f["conditions"]["blackout"].get("failsafe_status_msgs")
        for f in summary["graph_rows"]
        if f["controller"] == "lqi"
    ]
    lines += ["", f"Failsafe statuses through the blackout, per seed: {trips}.", ""]
    lines += _truth_lines(med)
    rest = swing_limited_time(math.hypot(1.0, 1.0), 2.5)
    return lines + [
        f"Physics' bound: moving the payload 1.41 m with its swing under 2.5° takes at least "
        f"2√(d / (g tan θ)) = {rest:.2f} s rest to rest.",
        "",
    ]


def _truth_lines(med) -> list[str]:
    """Return the LQI on the estimate against the LQI on the truth, per figure."""
    lines = [
        "Fed the EKF's estimate (graph) against fed the truth (core loop): relative difference "
        "of the medians.",
        "",
        "| condition | " + " | ".join(HEADLINE_LABELS[k][0] for k in TRUTH_FIGURES) + " |",
        "|---|" + "---|" * len(TRUTH_FIGURES),
    ]
    for condition in ("nominal", "gust"):
        cells = []
        for k in TRUTH_FIGURES:
            a, b = med("lqi", condition, k), med("lqi (truth)", condition, k)
            known = a is not None and b is not None and b != 0
            cells.append(f"{(a - b) / b * 100:+.0f} %" if known else "—")
        lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    return lines + [""]


SETTLING = ("settling_x_s", "settling_y_s")


def target_holds(value: float | None, limit: float | None, strict: bool) -> bool:
    """Say whether ``value`` meets ``limit`` (None: never settled; it meets nothing)."""
    if value is None:
        return False
    if limit is None:
        return True
    return value < limit if strict else value <= limit


TRUTH_FIGURES = ("max_swing_deg", "settling_x_s", "settling_y_s", "payload_drift_m")


def swing_limited_time(
    distance: float, max_swing_deg: float, g: float = default("gravity")
) -> float:
    """Return the least rest-to-rest time of a move with the swing under ``max_swing_deg`` [s].

    The cable's angle follows the payload's acceleration (tan θ = a / g): bang-bang at
    a = g tan θ covers ``distance`` in 2√(d / a).
    """
    return 2.0 * math.sqrt(distance / (g * math.tan(math.radians(max_swing_deg))))


def _verdict_section(summary, modes) -> list[str]:
    verdict = summary.get("fo_versus_io")
    if not verdict:
        return []
    lines = [
        "## Does FO beat IO?",
        "",
        "A controller is called better on a figure only when its worst seed beats the other's "
        "best seed; otherwise the spread over seeds overlaps and there is no verdict.",
        "",
        "| condition | " + " | ".join(v[0] for v in HEADLINE_LABELS.values()) + " |",
        "|---|" + "---|" * len(HEADLINE_LABELS),
    ]
    for condition in CONDITIONS:
        cells = [verdict[condition][k] for k in HEADLINE_LABELS]
        lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    cost = [verdict[c]["cost"] for c in CONDITIONS]
    if all(v == "FO" for v in cost):
        text = "FO beats IO on the objective under every condition, beyond the seeds' spread."
    elif all(v == "IO" for v in cost):
        text = "IO beats FO on the objective under every condition, beyond the seeds' spread."
    else:
        text = (
            "On the objective: "
            + ", ".join(f"{c} {v}" for c, v in zip(CONDITIONS, cost))
            + " (overlap: the seeds' spread does not separate them)."
        )
    return lines + ["", text, ""]


def _gains_section(summary, modes) -> list[str]:
    lines = [
        "## Table 6.1 beside the tuned gains (representative seed: the lowest cost)",
        "",
        "| gain | IO thesis | IO tuned | FO thesis | FO tuned |",
        "|---|---|---|---|---|",
    ]
    tables = {m: TABLE_6_1[m].to_flat() for m in ("io", "fo")}
    tuned = {m: _representative(summary, m)["gains"] if m in modes else {} for m in ("io", "fo")}
    for name in tables["fo"]:
        cells = []
        for m in ("io", "fo"):
            value = tuned[m].get(name)
            cells += [f"{tables[m][name]:.4f}", "—" if value is None else f"{value:.4f}"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "smc" in modes:
        gains = _representative(summary, "smc")["gains"]
        lines += [
            "",
            "SMC gains (thesis gives none): "
            + ", ".join(f"{k} {v:.3f}" for k, v in gains.items()),
        ]
    return lines + [""]


def _table_7_1_section(summary, modes) -> list[str]:
    lines = [
        "## Table 7.1 beside slung's (payload, core closed loop, nominal, representative seed)",
        "",
        "| controller | gains | settling x | overshoot x | settling y | overshoot y | SSE x / y | "
        "max swing |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        ref = TABLE_7_1[m]
        lines.append(
            f"| {m.upper()} | thesis | {ref['x']['settling_time_s']:.2f} s | "
            f"{ref['x']['overshoot_pct']:.2f} % | "
            f"{ref['y']['settling_time_s']:.2f} s | {ref['y']['overshoot_pct']:.2f} % | 0 m | "
            f"{_fmt(ref['max_swing_deg'], 1, '°')} |"
        )
        flights = {
            "start": summary["start_flights"][m]["nominal"],
            "tuned": _representative(summary, m)["flights"]["nominal"],
        }
        for label, f in flights.items():
            lines.append(
                f"| {m.upper()} | {label} | {_fmt(f['x']['settling_time_s'], 2, ' s')} | "
                f"{f['x']['overshoot_pct']:.2f} % | {_fmt(f['y']['settling_time_s'], 2, ' s')} | "
                f"{f['y']['overshoot_pct']:.2f} % | {f['x']['steady_state_error_m'] * 1000:.1f} / "
                f"{f['y']['steady_state_error_m'] * 1000:.1f} mm | {f['max_swing_deg']:.1f}° |"
            )
    return lines + [""]


def _robustness_section(summary, modes) -> list[str]:
    lines = [
        "## Robustness (representative seed; thesis §6.3: flight-test drift IO ±20 cm, FO ±10 cm)",
        "",
        f"Drift: largest |drone − setpoint| in x / y over the last {HOLD_WINDOW_S:.0f} s (the "
        "hold). `delay_10ms`: "
        + summary["conditions"]["delay_10ms"]
        + "; `gust`: Dryden turbulence (σ 1.0 / 0.5 m/s, L 5 m, V 2 m/s) with drag 0.3 / 0.2 "
        "N s/m on drone / payload, seed 11.",
        "",
        "| controller | condition | cost | settling x / y | drift x / y | max swing "
        "| hold swing |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in modes:
        for condition in CONDITIONS:
            f = _representative(summary, m)["flights"][condition]
            lines.append(
                f"| {m.upper()} | {condition} | {f['cost']:.2f} | "
                f"{_fmt(f['x']['settling_time_s'], 2)} / "
                f"{_fmt(f['y']['settling_time_s'], 2)} s | ±{f['drift_m']['x'] * 100:.1f} / "
                f"±{f['drift_m']['y'] * 100:.1f} cm | {f['max_swing_deg']:.1f}° | "
                f"{f['hold_swing_deg']:.1f}° |"
            )
    return lines + [""]


def _chattering_section(summary, modes) -> list[str]:
    lines = [
        "## Chattering (nominal, representative seed; total variation of τ per second, share at "
        "the torque limit)",
        "",
        "| controller | TV τx / τy / τz [N m/s] | at limit |",
        "|---|---|---|",
    ]
    for m in modes:
        c = _representative(summary, m)["flights"]["nominal"]["chattering"]
        tv = " / ".join(f"{v:.2f}" for v in c["torque_total_variation_per_s"])
        lim = " / ".join(f"{v * 100:.1f} %" for v in c["torque_at_limit_share"])
        lines.append(f"| {m.upper()} | {tv} | {lim} |")
    return lines + [""]


def _graph_section(summary, modes) -> list[str]:
    if not summary.get("graph_runs"):
        return []
    lines = [
        "## The representative gains through the ROS graph (`slung run`, bags in `run-<mode>/`)",
        "",
        "| controller | settling x | settling y | overshoot x / y | max swing | missed steps |",
        "|---|---|---|---|---|---|",
    ]
    for m, s in summary["graph_runs"].items():
        if "error" in s:
            lines.append(f"| {m.upper()} | {s['error']} | | | | |")
            continue
        p = s["payload"]
        lines.append(
            f"| {m.upper()} | {_fmt(p['x']['settling_time_s'], 2, ' s')} | "
            f"{_fmt(p['y']['settling_time_s'], 2, ' s')} | {_fmt(p['x']['overshoot_pct'], 2)} / "
            f"{_fmt(p['y']['overshoot_pct'], 2)} % | {s['max_swing_deg']:.1f}° | "
            f"{s['missed_steps']} |"
        )
    return lines + [""]
