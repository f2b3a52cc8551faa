"""What a run's folder holds beside its bag: ``summary.json``, ``report.md``, figures, animation.

``write_outputs`` serves ``slung run`` (after the flight), ``slung report`` (a bag again),
``slung replay`` and ``slung bag recover``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import os
import pathlib

from slung_analysis.core.animation import animate_run
from slung_analysis.core.figures import FIGURE_GROUPS, plot_run
from slung_analysis.core.markdown import report_markdown
from slung_analysis.core.series import load_series
from slung_analysis.core.summary import summarize, write_summary
from slung_analysis.core.thesis import DIFFERENCES_NOTE
from slung_bringup.core.configuration import bag_configuration


def write_outputs(
    bag: pathlib.Path,
    out: pathlib.Path,
    step_time: float,
    notes: str | None = None,
    animate: bool = True,
    final: pathlib.Path | None = None,
    figures: bool = True,
) -> int:
    """summary.json, report.md, figures and (``animate``) animation.gif of a bag into ``out``.

    ``final``: where ``out`` will be moved (a staging directory's destination), for the paths
    printed. ``figures=False``: summary and report only (what fits after a signal). ``notes``:
    text for the report's end (None: the scenario's own, as ``scenario_notes`` gives it).
    """
    series = load_series(bag)
    summary = summarize(series, step_time)
    title = f"{summary.get('scenario')}, {summary.get('controller')}"
    movie = out / "animation.gif"
    jobs = [(animate_run, bag, series, movie, title)] if figures and animate else []
    if figures:
        jobs += [(plot_run, series, out, title, step_time, g) for g in range(len(FIGURE_GROUPS))]
    with _side_by_side(jobs) as results:
        write_summary(out / "summary.json", summary)
    done = results()
    animated = done.pop(0) if figures and animate else False
    drawn = ([movie] if animated else []) + [path for paths in done for path in paths]
    if notes is None:
        notes = scenario_notes(summary.get("scenario"))
    (out / "report.md").write_text(report_markdown(summary, drawn, notes))
    print_summary(summary)
    shown = final or out
    # the bag's place once the run is where it goes: inside ``out``, or where it was read from
    where = shown / bag.name if bag.parent.resolve() == out.resolve() else bag
    print(f"  bag {where}; report {shown / 'report.md'}")
    return 0


@contextlib.contextmanager
def _side_by_side(jobs: list[tuple]):
    """Run each ``(function, *args)`` of ``jobs`` in forked processes, one per core, meanwhile.

    The animation and the figures' groups are each a process's work of matplotlib: side by side
    the finish takes about the longest of them, not their sum. Yields a getter of the results,
    in the order of ``jobs``; an exception in one is raised by it.
    """
    if not jobs:
        yield list
        return
    context = multiprocessing.get_context("fork")  # the workers start with matplotlib imported
    workers = min(len(jobs), len(os.sched_getaffinity(0)))
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
        futures = [pool.submit(function, *args) for function, *args in jobs]
        yield lambda: [future.result() for future in futures]


def scenario_notes(scenario: str | None) -> str:
    """Return what a scenario's report says at its end (thesis_step: why it differs)."""
    return DIFFERENCES_NOTE if scenario == "thesis_step" else ""


def print_summary(summary: dict) -> None:
    """Print a run's figures for a person: the survey's for a survey, else the step's."""
    wall = summary["wall_time_s"]
    rate = f"real-time factor {summary['real_time_factor']:.2f}" if wall else "no wall time"
    shown = f"{wall:.1f} s wall ({rate})" if wall else "(replayed: no wall time)"
    print(
        f"  sim {summary['sim_time_s']:.2f} s in {shown}, missed steps {summary['missed_steps']}"
    )
    survey, height = summary.get("survey"), summary.get("terrain_following")
    if survey is not None and survey["lines"]:
        print(
            f"  survey: {survey['lines']} lines, coverage {survey['coverage_pct']:.0f} %, "
            f"cross-track RMS {100 * survey['cross_track_rms_m']:.1f} cm "
            f"(max {100 * survey['cross_track_max_m']:.1f} cm)"
        )
        if height is not None:
            print(
                f"  antenna height: RMS error {100 * height['antenna_height_rms_error_m']:.1f} cm "
                f"(max {100 * height['antenna_height_max_error_m']:.1f} cm)"
            )
    elif survey is not None:
        print("  survey: the antenna was never on a line (farther than half a spacing off)")
    else:
        for axis in ("x", "y"):  # the step is in x and y
            m = summary["payload"][axis]
            if m["settling_time_s"] is None and m["overshoot_pct"] is None:
                continue
            settling = "-" if m["settling_time_s"] is None else f"{m['settling_time_s']:.2f} s"
            overshoot = "-" if m["overshoot_pct"] is None else f"{m['overshoot_pct']:.1f} %"
            print(
                f"  payload {axis}: settling {settling}, overshoot {overshoot}, "
                f"steady-state error {1000 * m['steady_state_error_m']:.1f} mm"
            )
    print(f"  max swing {summary['max_swing_deg']:.1f} deg")


def step_time_of(given: float | None, bag: pathlib.Path) -> float:
    """Return the x/y step time: ``given``, else the recorded scenario's, else 5 s."""
    if given is not None:
        return given
    recorded = bag_configuration(bag) or {}
    return float(recorded.get("scenario", {}).get("step_time", 5.0))
