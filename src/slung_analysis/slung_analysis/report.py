"""What a run's folder holds beside its bag: ``summary.json``, ``report.md``, figures, animation.

``write_outputs`` serves ``slung run`` (after the flight), ``slung report`` (a bag again),
``slung replay`` and ``slung bag recover``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import pathlib

from slung_analysis.core.animation import animate_run
from slung_analysis.core.figures import plot_run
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
    write_summary(out / "summary.json", summary)
    title = f"{summary.get('scenario')}, {summary.get('controller')}"
    movie = out / "animation.gif"
    with _beside(animate_run, bag, series, movie, title, when=figures and animate) as animated:
        drawn = plot_run(series, out, title, step_time) if figures else []
    if animated():
        drawn = [movie, *drawn]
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
def _beside(work, *args, when: bool = True):
    """Run ``work(*args)`` in a forked process while the block runs; yield its result's getter.

    The animation and the figures are each a core's work of matplotlib: side by side on two
    cores the finish takes the longer of the two, not their sum. ``when`` False: nothing runs,
    the getter gives False. An exception in ``work`` is raised by the getter.
    """
    if not when:
        yield lambda: False
        return
    context = multiprocessing.get_context("fork")  # the series is shared, not pickled
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        future = pool.submit(work, *args)
        yield future.result
        future.result()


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
