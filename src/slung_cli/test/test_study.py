"""``slung study plants``: the grid's plants are the plants flown; a study resumes."""

from __future__ import annotations

import json

import pytest

from slung_bringup.core.scenario import load_scenario
from slung_cli.main import main
from slung_cli.testing import SHORT_STEP, set_arguments
from slung_experiments import study as study_module
from slung_experiments.study import Plant, load_grid, plant_scenario
from slung_experiments.tune import tuning_problem
from slung_model.dynamics import payload_position


def _payload_height(problem) -> float:
    """Return the payload's start height (ENU z) from the initial state and the cable."""
    return float(payload_position(problem.initial_state, problem.plant.params)[2])


def test_a_plant_of_the_grid_is_the_plant_that_flies_and_starts_as_high_as_the_scenario():
    base = tuning_problem(load_scenario("thesis_step"), "io")
    plant = Plant(cable_length=2.0, mass_ratio=0.4, damping_scale=4.0)
    problem = tuning_problem(plant_scenario("thesis_step", plant, [])[0], "io")
    p = problem.plant.params
    assert p.cable_length == 2.0
    assert p.payload_mass == pytest.approx(0.4 * p.drone_mass)
    assert p.damping == pytest.approx(4.0 * base.plant.params.damping)
    # the drone starts and flies 1 m higher: the payload starts as high above the ground
    assert _payload_height(problem) == pytest.approx(_payload_height(base), abs=1e-9)
    assert problem.initial_state[2] == pytest.approx(base.initial_state[2] + 1.0)
    for t in (0.0, 4.0, 20.0):
        assert problem.trajectory.at(t).z == pytest.approx(base.trajectory.at(t).z + 1.0)
        assert problem.trajectory.at(t).x == base.trajectory.at(t).x


def test_grids_list_plants_or_span_every_combination_of_their_axes(tmp_path):
    name, full = load_grid("full")
    assert name == "plants-full" and len(full) == 27 == len(set(full))
    assert {p.cable_length for p in full} == {0.5, 1.0, 2.0}
    _, reduced = load_grid("reduced")
    assert Plant(1.0, 0.159, 1.0) in reduced
    bad = tmp_path / "bad.yaml"
    bad.write_text("axes: {cable_length: [1.0], mass_ratio: [0.2]}\n")
    with pytest.raises(ValueError, match="damping_scale"):
        load_grid(str(bad))
    with pytest.raises(ValueError, match="no plant grid"):
        load_grid("nonexistent")


def _study(grid, out, iterations=1, workers=1) -> int:
    return main(
        [
            "study",
            "plants",
            "--grid",
            str(grid),
            "--seeds",
            "1",
            "--swarm",
            "4",
            "--iterations",
            str(iterations),
            "--workers",
            str(workers),
            *set_arguments(SHORT_STEP),
            "--out",
            str(out),
        ]
    )


def test_a_study_reports_every_plant_and_resumes_without_tuning_again(tmp_path, monkeypatch):
    grid = tmp_path / "grid.yaml"
    grid.write_text("plants:\n  - {cable_length: 0.5, mass_ratio: 0.2, damping_scale: 1.0}\n")
    out = tmp_path / "study"
    assert _study(grid, out) == 0
    first = json.loads((out / "study.json").read_text())
    (entry,) = first["plants"]
    assert entry["name"] == "L0.5-r0.2-b1"
    assert {t["controller"] for t in entry["tunings"]} == {"io", "fo"}
    compare = json.loads((out / entry["name"] / "compare.json").read_text())
    assert entry["fo_versus_io"] == compare["fo_versus_io"]
    for condition in ("nominal", "delay_10ms", "gust"):
        assert set(entry["fo_versus_io"][condition].values()) <= {"FO", "IO", "overlap"}
    assert (out / "study.png").stat().st_size > 0
    assert "L0.5-r0.2-b1" in (out / "study.md").read_text()

    def no_tuning(*args, **kwargs):
        raise RuntimeError("tuned again")

    monkeypatch.setattr(study_module, "run_compare", no_tuning)
    assert _study(grid, out) == 0  # the finished plant is read back
    again = json.loads((out / "study.json").read_text())
    assert again["plants"] == first["plants"]
    assert _study(grid, out, iterations=2) == 1  # other settings: the plant is studied afresh


def test_plants_fly_side_by_side_where_the_cluster_has_threads_for_them(tmp_path):
    grid = tmp_path / "grid.yaml"
    grid.write_text("axes: {cable_length: [0.8, 1.2], mass_ratio: [0.2], damping_scale: [1.0]}\n")
    out = tmp_path / "study"
    assert _study(grid, out, workers=4) == 0  # 4 threads: both plants' 2 tunings at once
    study = json.loads((out / "study.json").read_text())
    assert [e["name"] for e in study["plants"]] == ["L0.8-r0.2-b1", "L1.2-r0.2-b1"]
    for entry in study["plants"]:  # each plant flew its own cable
        compare = json.loads((out / entry["name"] / "compare.json").read_text())
        assert f"plant.cable_length={entry['cable_length']!r}" in compare["study_key"]["plant"]
    spans = list(study["plant_spans_s"].values())  # the plants overlapped in time:
    assert max(s[0] for s in spans) < min(s[1] for s in spans)  # each began before any ended
