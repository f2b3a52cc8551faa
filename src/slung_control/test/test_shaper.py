"""Input shaping: ZV and ZVD against the swing of a pendulum under a moving pivot (scipy)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slung_control.core.shaper import impulses, shaped, swing_mode
from slung_control.core.trajectory import StepTrajectory, Waypoint

L, G, M, m, B = 1.0, 9.81, 1.1, 0.175, 0.0073


def residual_swing(shaper: str, omega_error: float = 0.0) -> float:
    """Return the swing amplitude [rad] left after a 0.1 m step of a pendulum's pivot.

    The pivot follows the shaped setpoint through a critically damped second-order lag of
    8 rad/s (a drone's position loop); the pendulum is the nonlinear one, integrated by scipy.
    """
    omega, zeta = swing_mode(L, M, m, B, G, drone="held")
    steps = StepTrajectory([Waypoint(0.0, 0, 0, 0), Waypoint(1.0, 0.1, 0, 0)])
    schedule = shaped(steps, impulses(shaper, omega * (1.0 + omega_error), zeta))
    w = 8.0

    def rhs(t, y):
        x, v, theta, rate = y
        accel = w * w * (schedule.at(t).x - x) - 2.0 * w * v
        theta_acc = (-G * math.sin(theta) - accel * math.cos(theta)) / L - B / m * rate
        return [v, accel, rate, theta_acc]

    sol = solve_ivp(rhs, (0.0, 12.0), [0, 0, 0, 0], max_step=0.002, rtol=1e-8, atol=1e-10)
    late = sol.t > 6.0  # every impulse given and the lag settled
    return float(np.max(np.abs(sol.y[2, late])))


def test_zv_and_zvd_leave_under_5_percent_of_the_unshaped_residual_swing():
    unshaped = residual_swing("none")
    assert unshaped > math.radians(2.0)  # the step does swing the payload
    zv, zvd = residual_swing("zv"), residual_swing("zvd")
    print(f"residual swing of the unshaped: ZV {zv / unshaped:.2%}, ZVD {zvd / unshaped:.3%}")
    assert zv <= 0.05 * unshaped
    assert zvd <= 0.05 * unshaped


def test_zvd_is_the_robust_one_to_a_frequency_error():
    """With the frequency 15 % off: ZV leaves |cos(π/2.3)| ≈ 20 %, ZVD its square, ≈ 4 %."""
    unshaped = residual_swing("none")
    expected = abs(math.cos(math.pi / (2 * 1.15)))
    assert residual_swing("zv", 0.15) / unshaped == pytest.approx(expected, abs=0.02)
    assert residual_swing("zvd", 0.15) / unshaped == pytest.approx(expected**2, abs=0.01)


def test_impulses_follow_the_closed_forms():
    omega, zeta = 3.0, 0.1
    root = math.sqrt(1 - zeta**2)
    k = math.exp(-zeta * math.pi / root)
    half = math.pi / (omega * root)
    zv = impulses("zv", omega, zeta)
    assert [v for pulse in zv for v in pulse] == pytest.approx(
        [0.0, 1 / (1 + k), half, k / (1 + k)]
    )
    zvd = impulses("zvd", omega, zeta)
    assert [a for _, a in zvd] == pytest.approx([1, 2 * k, k * k] / np.float64((1 + k) ** 2))
    assert [t for t, _ in zvd] == pytest.approx([0.0, half, 2 * half])


def test_a_shaped_schedule_is_a_schedule_of_smaller_steps_that_ends_at_the_setpoint():
    steps = StepTrajectory([Waypoint(0.0, 0, 0, 1.3), Waypoint(5.0, 1.0, 1.0, 1.3)])
    out = shaped(steps, impulses("zv", 3.0, 0.0))
    assert [w.time for w in out.waypoints] == pytest.approx(
        [0.0, math.pi / 3.0, 5.0, 5.0 + math.pi / 3.0]
    )
    assert out.at(5.5).x == pytest.approx(0.5)
    assert (out.at(100.0).x, out.at(100.0).z) == pytest.approx((1.0, 1.3))


def test_the_two_swing_models():
    held = swing_mode(L, M, m, B, G, drone="held")
    free = swing_mode(L, M, m, B, G, drone="free")
    assert held[0] == pytest.approx(math.sqrt(G / L))
    assert free[0] == pytest.approx(math.sqrt(G * (M + m) / (M * L)))
    with pytest.raises(ValueError, match="shaper_model"):
        swing_mode(L, M, m, B, G, drone="loose")
    with pytest.raises(ValueError, match="shaper"):
        impulses("zvdd", 3.0, 0.0)
