"""Named parameter sets: ``ekf.preset`` changes the defaults, an explicit value still wins.

Checked without a graph: a scenario resolved with ``--set ekf.preset=outdoor`` runs every value
of the outdoor filter (the augmented model, the ring table, the accelerometer's R); a value set
beside it is kept; ``gpr_survey`` flies the outdoor filter; a replay that swaps the recorded
preset keeps what the run set explicitly; an unknown preset is refused by name.
"""

from __future__ import annotations

import pytest

from slung_analysis.replay import ekf_values
from slung_bringup.core.configuration import resolve_run
from slung_bringup.core.scenario import load_scenario
from slung_estimation.core.config import OUTDOOR, PRESETS, ekf_parameters, estimator_config
from slung_model.parameters import ParameterRangeError


def ekf_of(*sets: str) -> dict:
    return resolve_run(load_scenario("thesis_step", list(sets)))["nodes"]["ekf"]


def test_the_outdoor_preset_sets_every_value_of_the_outdoor_filter():
    ekf = ekf_of("ekf.preset=outdoor")
    assert ekf["preset"] == "outdoor"
    for name, value in OUTDOOR.items():
        assert ekf[name] == pytest.approx(value), name
    config = estimator_config(ekf)  # and the core filter built from them is the augmented one
    assert config.disturbance_noise and config.accel_noise and any(config.ring_error)


def test_an_explicit_value_wins_over_the_preset_and_the_default_is_the_thesis_filter():
    ekf = ekf_of("ekf.preset=outdoor", "ekf.accel_interval=0.01", "ekf.model=slung")
    assert ekf["accel_interval"] == 0.01 and ekf["model"] == "slung"
    assert ekf["ring_phase_noise"] == OUTDOOR["ring_phase_noise"]
    thesis = ekf_of()
    assert thesis["preset"] == "thesis" and thesis["model"] == "slung"
    assert thesis["payload_noise"] == [8e-5, 9e-6]  # eq. 4.32


def test_gpr_survey_flies_the_outdoor_filter():
    ekf = resolve_run(load_scenario("gpr_survey", []))["nodes"]["ekf"]
    assert ekf["preset"] == "outdoor" and ekf["model"] == "disturbance"


def test_a_replay_swapping_the_preset_keeps_what_the_run_set_explicitly():
    recorded = ekf_of("ekf.preset=outdoor", "ekf.lag=0.3")
    values, taken = ekf_values(recorded, {"preset": "thesis"})
    assert taken == {"lag": 0.3}  # the only value set on top of the recorded preset
    assert values["preset"] == "thesis" and values["model"] == "slung" and values["lag"] == 0.3
    same, _ = ekf_values(recorded, {})
    assert same == recorded


def test_an_unknown_preset_is_refused_by_name():
    with pytest.raises(ParameterRangeError, match="preset"):
        ekf_parameters("windy")
    with pytest.raises(ParameterRangeError, match="preset"):
        ekf_of("ekf.preset=windy")
    assert set(PRESETS) == {"thesis", "outdoor"}
