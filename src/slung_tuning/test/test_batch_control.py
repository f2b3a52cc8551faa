"""The swarm's controllers (``batch_control``): every column equals its controller on floats."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slung_control.core.controller import CascadeController, ControllerConfig
from slung_control.core.gains import DEFAULT_GAINS, from_flat
from slung_model.rotations import quaternion_from_rpy
from slung_tuning.batch_control import BatchCascadeController, make_batch_controller


@pytest.mark.parametrize("mode", ["io", "fo"])
def test_a_batch_of_controllers_equals_each_controller_on_floats(mode):
    """A batch's steps against single controllers on floats.

    Its compiled step (one setpoint) and its numpy step (a setpoint per column), through
    saturation, anti-windup and the integral band.
    """
    rng = np.random.default_rng(11)
    n = 4
    base = DEFAULT_GAINS[mode]
    names = base.tunable_names(mode)
    flat = {k: base.to_flat()[k] * rng.uniform(0.7, 1.3, n) for k in names}
    config = ControllerConfig(mode=mode, force_limit_xy=0.8, integral_band=0.4, gains=base)
    batch = BatchCascadeController(replace(config, gains=from_flat(base, flat)))
    singles = [
        CascadeController(
            replace(config, gains=from_flat(base, {k: float(v[i]) for k, v in flat.items()}))
        )
        for i in range(n)
    ]
    saw_frozen = saw_saturated = False
    for step in range(300):
        position = rng.normal((0.0, 0.0, 1.0), 0.3, (n, 3))
        angles = rng.normal(0.0, 0.05, (n, 3))
        quaternion = np.array([quaternion_from_rpy(*a) for a in angles])
        rates = rng.normal(0.0, 0.3, (n, 3))
        setpoint = (1.0, -0.5, 1.2) if step < 200 else tuple(rng.normal(0.0, 0.5, (3, n)))
        out = batch.step(setpoint, position.T.copy(), quaternion.T.copy(), rates.T.copy())
        for i, single in enumerate(singles):
            wanted = single.step(
                setpoint if step < 200 else [float(s[i]) for s in setpoint],
                position[i].tolist(),
                quaternion[i].tolist(),
                rates[i].tolist(),
            )
            got = [out.thrust[i], *(t[i] for t in out.torque), *(f[i] for f in out.i_term)]
            assert got == pytest.approx(
                [wanted.thrust, *wanted.torque, *wanted.i_term], rel=0, abs=1e-12
            )
            assert bool(out.anti_windup[i]) == bool(wanted.anti_windup)
            assert bool(out.saturated[i]) == bool(wanted.saturated)
            saw_frozen |= bool(wanted.anti_windup)
            saw_saturated |= bool(wanted.saturated)
    assert saw_frozen and saw_saturated


def test_only_the_batched_laws_have_a_batch_controller():
    with pytest.raises(ValueError, match="one vehicle at a time"):
        make_batch_controller(ControllerConfig(mode="lqi", gains=DEFAULT_GAINS["lqi"]))
