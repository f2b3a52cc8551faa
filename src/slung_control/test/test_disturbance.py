"""The reference that holds the payload under external forces, on the LQI's linear model.

Facts checked: under a steady force on payload and drone the shifted reference is an
equilibrium of the drone + pendulum + attitude-loop model (every derivative zero); under a
force growing at a constant rate it is a trajectory of the model (its time derivative is what
the model's equations give), the payload standing still; the force filter's step response is
the critically damped closed form 1 − (1 + ωt) e^(−ωt).
"""

from __future__ import annotations

import numpy as np
import pytest

from slung_control.core.disturbance import ForceFilter, hold_shift
from slung_control.core.hover import AxisModel

MODEL = AxisModel(1.1, 0.175, 1.2, 0.0, 9.81, 0.0082, 0.1, 1.99, 0.28)


def forced(model: AxisModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (A, B, E) of [x_d, v_d, r, ṙ, θ, q] with E's columns the forces F_p, F_d."""
    A, B = model.matrices(payload=True)
    E = np.zeros((7, 2))
    E[3, 0] = 1.0 / model.payload_mass  # r̈ = ẍ_p − v̇_d: the payload's force over its mass
    E[1, 1] = 1.0 / model.drone_mass
    E[3, 1] = -1.0 / model.drone_mass
    return A[:6, :6], B[:6], E[:6]


def state_of(shift, payload_at: float = 0.0) -> np.ndarray:
    return np.array(
        [
            payload_at - shift.swing,
            -shift.swing_rate,
            shift.swing,
            shift.swing_rate,
            shift.tilt,
            shift.tilt_rate,
        ]
    )


def test_under_steady_forces_the_shifted_reference_is_the_models_equilibrium():
    A, B, E = forced(MODEL)
    forces = np.array([0.31, 0.45])  # a 4 m/s wind's drag on the box and the drone [N]
    shift = hold_shift(MODEL, (forces[0], 0.0, 0.0), (forces[1], 0.0))
    x = state_of(shift)
    assert A @ x + B[:, 0] * shift.force + E @ forces == pytest.approx(np.zeros(6), abs=1e-12)
    assert shift.swing == pytest.approx(MODEL.cable_length * 0.31 / (0.175 * 9.81))


def test_under_a_growing_force_the_reference_is_a_trajectory_with_the_payload_still():
    A, B, E = forced(MODEL)
    rate_p, rate_d = 0.2, 0.1  # N/s
    states, derivatives, times = [], [], np.linspace(0.0, 2.0, 5)
    for t in times:
        forces = np.array([0.1 + rate_p * t, 0.2 + rate_d * t])
        shift = hold_shift(MODEL, (forces[0], rate_p, 0.0), (forces[1], rate_d))
        x = state_of(shift)
        states.append(x)
        derivatives.append(A @ x + B[:, 0] * shift.force + E @ forces)  # the model's ẋ
        assert x[0] + x[2] == pytest.approx(0.0)  # the payload stays where it is
    # the reference's own derivative: it changes at constant rates, so its slope is exact
    slopes = np.diff(np.array(states), axis=0) / np.diff(times)[:, None]
    for derivative in derivatives:
        assert derivative == pytest.approx(slopes[0], abs=1e-9)


def test_the_force_filter_follows_a_step_as_a_critically_damped_second_order_system():
    omega, dt = 10.0, 0.001
    f = ForceFilter(omega, dt, 1)
    f.step(np.zeros(1))  # at rest on zero
    values, rates = [], []
    for _ in range(500):
        value, rate, _ = f.step(np.ones(1))
        values.append(value[0])
        rates.append(rate[0])
    t = dt * np.arange(1, 501)
    assert values == pytest.approx(1.0 - (1.0 + omega * t) * np.exp(-omega * t), abs=1e-9)
    assert rates == pytest.approx(omega * omega * t * np.exp(-omega * t), abs=1e-7)
