"""A survey bag's radargrams: the radar's own triggers, one gprMax model a trace. ROS-free.

A GPR unit is started before each line and stopped after it, and triggers on its own clock: at
a ``rate`` from its own start, or every ``distance`` metres its odometer runs (the antenna's
true path). Its stamps are its own: they are not the bag's message times. Each trace is
modelled at the antenna's *true* position and height at its instant (``radar_model``), so the
radargram is what the antenna saw where it really was, whatever the estimate says.
"""

from __future__ import annotations

from dataclasses import dataclass
import datetime

import numpy as np

from slung_analysis.core.series import RunSeries
from slung_control.core.trajectory import SurveyLine
from slung_model.subsurface import Subsurface, subsurface_from_dict
from slung_survey.core.radar_model import (
    RadarSettings,
    TracePlace,
    common_commands,
    input_file,
    layer_materials,
    model_grid,
    trace_commands,
)
from slung_survey.core.traces import distance_marks, survey_lines

#: The radar runs this long before each line starts and after it ends [s].
RADAR_LEAD = 0.5


@dataclass(frozen=True)
class RadarTrigger:
    """How the radar fires: every 1/``rate`` s or every ``distance`` m (exactly one)."""

    rate: float | None = None
    distance: float | None = None

    def __post_init__(self) -> None:
        if (self.rate is None) == (self.distance is None):
            raise ValueError("give the radar's trigger once: --trace-rate or --trace-distance")
        value = self.rate if self.rate is not None else self.distance
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"the radar's trigger must be > 0, got {value}")

    @property
    def interval(self) -> float:
        """The header's trace interval: s (by time) or m (by distance)."""
        return 1.0 / self.rate if self.rate is not None else float(self.distance)


@dataclass(frozen=True)
class LinePlan:
    """One line's radar file to be: its traces' instants and the antenna's true positions."""

    line: SurveyLine
    time: np.ndarray  # (n,) sim time of each trace [s]
    position: np.ndarray  # (n, 3) the antenna's true centre in map [m]

    @property
    def along(self) -> np.ndarray:
        """The line's unit direction in map."""
        d = np.subtract(self.line.end, self.line.start)
        return d / np.linalg.norm(d)


def true_antenna(series: RunSeries, t: np.ndarray) -> np.ndarray:
    """Return the true antenna (the payload box's bottom centre) at times ``t``."""
    if not len(series.t):
        raise ValueError("the bag has no truth (slung/truth): a radargram is simulated from it")
    position = np.column_stack([np.interp(t, series.t, series.payload[:, i]) for i in range(3)])
    position[:, 2] -= 0.5 * float(series.plant_parameter("box_size")[2])
    return position


def line_plans(series: RunSeries, trigger: RadarTrigger) -> list[LinePlan]:
    """Return each survey line's radar triggers (module docstring)."""
    lines = survey_lines(series)
    if not lines:
        raise ValueError("the bag's run flew no survey lines (plan one with slung survey plan)")
    plans = []
    for line in lines:
        start = max(line.t_on - RADAR_LEAD, float(series.t[0]))
        end = min(line.t_off + RADAR_LEAD, float(series.t[-1]))
        if end <= start:
            continue  # a line the run did not reach
        if trigger.rate is not None:
            times = (
                start + np.arange(int(np.floor((end - start) * trigger.rate)) + 1) / trigger.rate
            )
        else:
            inside = (series.t >= start) & (series.t <= end)
            times = distance_marks(
                series.t[inside], true_antenna(series, series.t[inside])[:, :2], trigger.distance
            )
        plans.append(LinePlan(line, times, true_antenna(series, times)))
    return plans


def survey_subsurface(series: RunSeries) -> Subsurface:
    """Return the subsurface the bag's scenario buried (the default soil for older bags)."""
    return subsurface_from_dict(series.configuration.get("subsurface"))


def line_inputs(
    plan: LinePlan,
    series: RunSeries,
    settings: RadarSettings,
    chunk: int,
) -> list[tuple[str, int, int]]:
    """Return the gprMax input files of a line's traces, ``chunk`` traces a file.

    Each as (text, models, first trace number).
    """
    subsurface = survey_subsurface(series)
    terrain = series.terrain()
    heights = plan.position[:, 2] - terrain.height_at(plan.position[:, 0], plan.position[:, 1])
    if heights.min() <= settings.offset:
        raise ValueError(
            f"line {plan.line.number}: the antenna came within {heights.min():.3f} m of the "
            "ground: a radar model needs it above the ground"
        )
    relief = _relief(plan, terrain, settings)
    grid = model_grid(settings, subsurface, float(heights.max()), relief)
    common = common_commands(grid, settings, f"slung line {plan.line.number}")
    common += layer_materials(subsurface)
    traces = [
        trace_commands(TracePlace(p, plan.along), grid, settings, terrain, subsurface)
        for p in plan.position
    ]
    return [
        (input_file(common, traces[i : i + chunk]), len(traces[i : i + chunk]), i + 1)
        for i in range(0, len(traces), chunk)
    ]


def _relief(plan: LinePlan, terrain, settings: RadarSettings) -> float:
    """How far the ground rises above its lowest point inside any one model's width [m]."""
    reach = settings.half_width + 0.2
    worst = 0.0
    for p in plan.position[:: max(1, len(plan.position) // 50)]:
        s = np.linspace(-reach, reach, 45)
        xy = p[:2] + np.outer(s, plan.along)
        g = terrain.height_at(xy[:, 0], xy[:, 1])
        worst = max(worst, float(g.max() - g.min()))
    return worst


def trace_stamps(times: np.ndarray, utc_start: datetime.datetime) -> list[datetime.datetime]:
    """Return the radar's UTC stamps of sim ``times`` (sim time 0 at ``utc_start``)."""
    return [utc_start + datetime.timedelta(seconds=float(t)) for t in times]
