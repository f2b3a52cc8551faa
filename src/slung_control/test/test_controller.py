"""Cascade controller: the thesis's sign rules, limits, anti-windup and failsafe."""

from __future__ import annotations

import numpy as np
import pytest

from slung_control.core.controller import (
    CascadeController,
    ControllerConfig,
    euler_from_quaternion,
)
from slung_control.core.gains import FO_GAINS, IO_GAINS, GainSet

LEVEL = [1.0, 0.0, 0.0, 0.0]
STILL = [0.0, 0.0, 0.0]


def test_table_6_1_defaults():
    assert IO_GAINS.x.kp == 1.1304 and IO_GAINS.z.ki == 5.8050 and IO_GAINS.yaw.kd == 0.2866
    assert FO_GAINS.y.xi == 1.2246 and FO_GAINS.pitch.zeta == 1.4381
    assert len(IO_GAINS.tunable_names("io")) == 15 and len(FO_GAINS.tunable_names("fo")) == 24
    assert GainSet.from_flat(FO_GAINS.to_flat(), IO_GAINS) == FO_GAINS


def test_force_to_command_mapping_signs_follow_equations_6_17_to_6_20():
    c = CascadeController(ControllerConfig(integral_band=0.0))
    out = c.step((1.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)  # target ahead in +x
    assert out.torque[1] > 0.0 and abs(out.torque[0]) < 1e-12  # +pitch: tilts towards +x
    c = CascadeController(ControllerConfig(integral_band=0.0))
    out = c.step((0.0, 1.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)  # target in +y
    assert out.torque[0] < 0.0  # -roll: tilts towards +y
    c = CascadeController(ControllerConfig(integral_band=0.0))
    out = c.step((0.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)
    assert out.thrust == pytest.approx(1.275 * 9.81)  # hover feed-forward, no error
    no_ff = CascadeController(ControllerConfig(hover_feedforward=False))
    assert no_ff.step((0.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL).thrust == pytest.approx(
        0.0, abs=1e-12
    )


def test_attitude_pd_pushes_back_to_level():
    c = CascadeController(ControllerConfig())
    roll = 0.1
    q = [np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0]
    out = c.step((0.0, 0.0, 1.0), [0.0, 0.0, 1.0], q, STILL)
    assert out.torque[0] == pytest.approx(-IO_GAINS.roll.kp * roll, rel=1e-9)
    out = c.step((0.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, [0.0, 0.5, 0.0])
    assert out.torque[1] == pytest.approx(-IO_GAINS.pitch.kd * 0.5, rel=1e-9)


def test_saturation_freezes_the_integrator():
    config = ControllerConfig(force_limit_xy=0.5, integral_band=0.0)
    c = CascadeController(config)
    first = c.step((5.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)
    for _ in range(2000):
        out = c.step((5.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)
    assert out.force[0] == pytest.approx(0.5)
    assert out.saturated and out.anti_windup
    # nothing accumulated while clipped: only the trapezoid's feed-through of the current sample
    assert (
        out.i_term[0] == pytest.approx(first.i_term[0])
        and out.i_term[0] <= IO_GAINS.x.ki * 5.0 * 1e-3
    )


def test_integral_band_limits_integration_to_near_the_setpoint():
    c = CascadeController(ControllerConfig(integral_band=0.05))
    for _ in range(1000):
        far = c.step((1.0, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)
    assert far.i_term[0] <= IO_GAINS.x.ki * 1.0 * 1e-3  # no accumulation, feed-through only
    for _ in range(1000):
        near = c.step((0.01, 0.0, 1.0), [0.0, 0.0, 1.0], LEVEL, STILL)
    assert near.i_term[0] == pytest.approx(IO_GAINS.x.ki * 0.01 * 1.0, rel=1e-3)


def test_failsafe_is_level_attitude_and_hover_thrust():
    c = CascadeController(ControllerConfig(mode="fo", gains=FO_GAINS))
    out = c.failsafe(LEVEL, STILL)
    assert out.failsafe and out.thrust == pytest.approx(1.275 * 9.81)
    assert np.allclose(out.torque, 0.0)


def test_io_mode_rejects_fractional_orders():
    with pytest.raises(ValueError, match="zeta"):
        CascadeController(ControllerConfig(mode="io", gains=FO_GAINS))


def test_euler_angles_of_a_known_rotation():
    roll, pitch, yaw = 0.2, -0.3, 0.9
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll / 2),
        np.sin(roll / 2),
        np.cos(pitch / 2),
        np.sin(pitch / 2),
        np.cos(yaw / 2),
        np.sin(yaw / 2),
    )
    q = (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
    assert np.allclose(euler_from_quaternion(*q), (roll, pitch, yaw))
    assert np.allclose(
        euler_from_quaternion(*[np.array([v]) for v in q]), [[roll], [pitch], [yaw]]
    )
