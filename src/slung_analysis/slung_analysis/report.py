"""What a run's folder holds beside its bag: ``summary.json``, ``report.md``, figures, animation.

``write_outputs`` serves ``slung run`` (after the flight), ``slung report`` (a bag again),
``slung replay`` and ``slung bag recover``.
"""

from __future__ import annotations

import pathlib

from slung_analysis.core.animation import animate_run
from slung_analysis.core.figures import plot_run
from slung_analysis.core.markdown import report_markdown
from slung_analysis.core.series import load_series
from slung_analysis.core.summary import summarize, write_summary
from slung_bringup.core.configuration import bag_configuration


def write_outputs(
    bag: pathlib.Path,
    out: pathlib.Path,
    step_time: float,
    notes: str = "",
    animate: bool = True,
    final: pathlib.Path | None = None,
    figures: bool = True,
) -> int:
    """summary.json, report.md, figures and (``animate``) animation.gif of a bag into ``out``.

    ``final``: where ``out`` will be moved (a staging directory's destination), for the paths
    printed. ``figures=False``: summary and report only (what fits after a signal).
    """
    series = load_series(bag)
    summary = summarize(series, step_time)
    write_summary(out / "summary.json", summary)
    title = f"{summary.get('scenario')}, {summary.get('controller')}"
    drawn = plot_run(series, out, title, step_time) if figures else []
    movie = out / "animation.gif"
    if figures and animate and animate_run(bag, series, movie, title):
        drawn = [movie, *drawn]
    (out / "report.md").write_text(report_markdown(summary, drawn, notes))
    p = summary["payload"]
    print(
        f"  sim {summary['sim_time_s']:.2f} s in {summary['wall_time_s'] or float('nan'):.2f} s "
        "wall "
        f"(real-time factor {summary['real_time_factor'] or float('nan'):.2f}), missed steps "
        f"{summary['missed_steps']}"
    )
    for axis in ("x", "y"):
        m = p[axis]
        if m["settling_time_s"] is not None or m["overshoot_pct"] is not None:
            print(
                f"  payload {axis}: settling {m['settling_time_s']} s, overshoot "
                f"{m['overshoot_pct']:.2f} %, "
                f"steady-state error {m['steady_state_error_m']:.4f} m"
            )
    shown = final or out
    print(
        f"  max swing {summary['max_swing_deg']:.1f} deg; bag {shown / bag.name}; "
        f"report {shown / 'report.md'}"
    )
    return 0


def step_time_of(given: float | None, bag: pathlib.Path) -> float:
    """Return the x/y step time: ``given``, else the recorded scenario's, else 5 s."""
    if given is not None:
        return given
    recorded = bag_configuration(bag) or {}
    return float(recorded.get("scenario", {}).get("step_time", 5.0))
