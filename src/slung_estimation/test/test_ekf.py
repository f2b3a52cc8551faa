"""EKF pieces against independent references: filterpy, closed-form van Loan, differences."""

from __future__ import annotations

from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
import numpy as np
import pytest

from slung_estimation.core.ekf import ExtendedKalmanFilter, van_loan
from slung_estimation.core.models import PendulumModel, SlungModel, complex_step_jacobians
from slung_model.dynamics import SlungParams


class LinearModel:
    """ẋ = G x + B u: a fixed linear model so both filters see the same A and Q."""

    def __init__(self, G, B):
        self.G, self.B = G, B

    def f(self, x, u):
        return self.G @ x + self.B @ u

    def jacobians(self, x, u):
        return self.G, self.B


def test_van_loan_equals_the_constant_velocity_closed_form():
    dt, q = 0.01, 0.7
    A, Qk = van_loan(
        np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.array([[q]]), dt
    )
    assert np.allclose(A, [[1.0, dt], [0.0, 1.0]], atol=1e-15)
    assert np.allclose(
        Qk, q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]), rtol=1e-10, atol=1e-18
    )


def test_predict_and_joseph_update_equal_filterpy():
    rng = np.random.default_rng(0)
    n = 10
    G = rng.normal(size=(n, n)) * 0.3
    B = rng.normal(size=(n, 5))
    Qu = np.diag(rng.uniform(0.001, 0.02, 5))
    dt = 0.005
    x0 = rng.normal(size=n)
    M = rng.normal(size=(n, n))
    P0 = M @ M.T + n * np.eye(n)
    ours = ExtendedKalmanFilter(LinearModel(G, B), x0, P0, Qu)
    ref = FilterpyEKF(dim_x=n, dim_z=3)
    ref.x, ref.P = x0.copy(), P0.copy()
    A, Qk = van_loan(G, B, Qu, dt)
    ours.predict(np.zeros(5), dt)
    ref.F, ref.Q = A, Qk
    ref.predict()
    assert np.allclose(ours.P, ref.P, rtol=0, atol=1e-9)
    H = np.hstack([np.eye(3), np.zeros((3, n - 3))])
    R = np.diag([1e-2, 2e-2, 3e-2])
    z = ours.x[:3] + np.array([0.05, -0.02, 0.01])
    ref.x = ours.x.copy()  # state propagation is the model's, covariances are compared
    ours.update(z, ours.x[:3], H, R, gate=False)
    ref.update(z, lambda x: H, lambda x: H @ x, R=R)
    assert np.allclose(ours.x, ref.x, rtol=0, atol=1e-9)
    assert np.allclose(ours.P, ref.P, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "model, x, u",
    [
        (
            SlungModel(SlungParams()),
            np.array([0.1, -0.2, 1.3, 0.35, 0.05, 0.2, -0.1, 0.05, -0.4, 0.3]),
            np.array([0.3, -0.2, 12.4, 0.05, -0.02]),
        ),
        (
            PendulumModel(SlungParams(cable_length=1.71, payload_mass=0.65)),
            np.array([0.1, 0.6, -0.3, 0.2]),
            np.array([0.01, -0.02]),
        ),
    ],
)
def test_jacobians_match_finite_differences(model, x, u):
    G, B = model.jacobians(x, u)
    h = 1e-6
    G_fd = np.column_stack(
        [(model.f(x + h * e, u) - model.f(x - h * e, u)) / (2 * h) for e in np.eye(len(x))]
    )
    B_fd = np.column_stack(
        [(model.f(x, u + h * e) - model.f(x, u - h * e)) / (2 * h) for e in np.eye(len(u))]
    )
    assert np.allclose(G, G_fd, rtol=1e-6, atol=1e-6)
    assert np.allclose(B, B_fd, rtol=1e-6, atol=1e-6)


def test_analytic_jacobians_equal_the_complex_step_of_the_same_dynamics():
    model = SlungModel(SlungParams())
    rng = np.random.default_rng(4)
    for _ in range(25):
        rel = rng.uniform(-0.6, 0.6, 2)
        x = np.array([0.2, -0.1, 1.3, 0.2 + rel[0], -0.1 + rel[1], *rng.normal(0.0, 1.0, 5)])
        u = np.array([*rng.normal(0.0, 1.0, 2), 12.5 + rng.normal(), *rng.normal(0.0, 0.3, 2)])
        G, B = model.jacobians(x, u)
        G_cs, B_cs = complex_step_jacobians(model.f, x, u)
        np.testing.assert_allclose(G, G_cs, rtol=0, atol=1e-12 * np.abs(G_cs).max())
        np.testing.assert_allclose(B, B_cs, rtol=0, atol=1e-12 * np.abs(B_cs).max())


def test_models_are_the_plants_dynamics():
    from slung_model import dynamics

    params = SlungParams()
    state = dynamics.initial_state(
        (0.1, 0.2, 1.3),
        payload_offset=(0.2, -0.1),
        drone_velocity=(0.1, 0, 0),
        payload_relative_velocity=(0.3, 0.2),
    )
    # a level drone: 12 N of thrust along z plus an external (0.4, -0.3, 0) N is u = (0.4, -0.3,
    # 12, 0, 0)
    d, _ = dynamics.state_derivative(
        state, 12.0, (0.0, 0.0, 0.0), (0.4, -0.3, 0.0), (0.0, 0.0, 0.0), params
    )
    f = SlungModel(params).f(state[:10], np.array([0.4, -0.3, 12.0, 0.0, 0.0]))
    assert np.allclose(f, d[:10], atol=1e-12)


def test_gate_rejects_an_outlier_and_the_covariance_stays_positive():
    f = ExtendedKalmanFilter(
        LinearModel(np.zeros((2, 2)), np.eye(2)), np.zeros(2), np.eye(2) * 1e-4, np.eye(2) * 1e-6
    )
    H, R = np.eye(2), np.eye(2) * 1e-4
    outlier = f.update(np.array([1.0, 0.0]), f.x, H, R)
    assert not outlier.accepted and outlier.nis > 1000 and np.array_equal(f.x, np.zeros(2))
    good = f.update(np.array([0.01, 0.0]), f.x, H, R)
    assert good.accepted and f.healthy()
    f.P[0, 0] = np.nan
    assert not f.healthy()


def test_a_consider_update_leaves_the_consider_states_and_its_p_is_its_error_covariance():
    """Schmidt's consider update: the gain is zero on the consider states, P⁺ stays true.

    Checked by Monte Carlo: truths drawn from N(x̂, P), measurements z = H x + v, the same update
    applied to each; the sample covariance of x⁺ − x is the filter's P⁺, and the updated states
    are worse than the optimal update's but better than no update.
    """
    rng = np.random.default_rng(4)
    n, m = 6, 2
    M = rng.normal(size=(n, n))
    P0 = M @ M.T + np.eye(n)
    H, R = rng.normal(size=(m, n)), np.diag([0.5, 0.2])
    updated = np.array([0, 1, 2])
    filters = {
        kind: ExtendedKalmanFilter(LinearModel(np.zeros((n, n)), np.eye(n)), np.zeros(n), P0, P0)
        for kind in ("consider", "optimal")
    }
    truths = rng.multivariate_normal(np.zeros(n), P0, 40000)
    z = truths @ H.T + rng.multivariate_normal(np.zeros(m), R, len(truths))
    gains = {}
    for kind, f in filters.items():
        f.update(
            np.ones(m),
            np.zeros(m),
            H,
            R,
            gate=False,
            updated=updated if kind == "consider" else None,
        )
        gains[kind] = f.x  # x⁺ = K · 1: the gain's row sums
    assert np.array_equal(gains["consider"][3:], np.zeros(3))
    assert np.allclose(gains["consider"][:3], gains["optimal"][:3])  # the same rows of K
    K = np.linalg.solve(H @ P0 @ H.T + R, H @ P0).T
    K[3:] = 0.0
    error = (z @ K.T) - truths  # x̂ = 0 before: x⁺ = K z
    sample = np.cov(error.T)
    P = filters["consider"].P
    assert np.allclose(sample, P, rtol=0.0, atol=0.04 * np.max(np.diag(P)))
    assert np.allclose(P[3:, 3:], P0[3:, 3:])  # nothing learnt about the consider states
    optimal = np.diag(filters["optimal"].P)[:3]
    assert np.all(optimal <= np.diag(P)[:3] + 1e-12) and np.all(np.diag(P)[:3] < np.diag(P0)[:3])
