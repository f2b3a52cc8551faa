"""EKF process models built on the plant's own dynamics (one model, not a copy), ROS-free.

* ``SlungModel``: thesis eq. 4.28, x = [xd yd zd xp yp vxd vyd vzd vxp vyp], inputs
  u = [Fdx Fdy Fdz Fpx Fpy] (eq. 4.29: forces on drone and payload in map, gravity in the model).
* ``DisturbanceModel``: the 10 states plus the unknown forces on drone and payload as random
  walks (15 states), for flights the model does not describe (wind, wrong mass or damping).
* ``PendulumModel``: thesis eq. 4.17, x = [xp yp vxp vyp] with the drone fixed at the origin;
  inputs u = [Fpx Fpy].
* ``FreeBodiesModel``: the same 10 states while the cable carries no tension (slack, or the
  payload resting on the ground): the drone flies free under thrust and gravity, the payload
  flies free (``resting=False``) or is held by the ground's friction (``resting=True``).

Both evaluate ``slung_model.dynamics.translational_acceleration``. The 10-state model's
Jacobians G = ∂f/∂x and B = ∂f/∂u (eqs. 4.5-4.6) are the plant's analytic
``acceleration_jacobian`` (the EKF's hot path); ``complex_step_jacobians`` — f(x + i h e_j) =
f + i h ∂f/∂x_j + O(h²), exact to round-off, all columns in one vectorized evaluation of the
element-wise dynamics on complex arrays — serves the pendulum model and checks the analytic one.
"""

from __future__ import annotations

from dataclasses import replace
import math

import numpy as np

from slung_model.dynamics import (
    SlungParams,
    acceleration_jacobian,
    rk4_combination,
    translational_acceleration,
)

COMPLEX_STEP = 1e-30


class SlungModel:
    """10-state drone + payload model of thesis §3.2 / eq. 4.28."""

    n_states, n_inputs = 10, 5

    def __init__(self, params: SlungParams):
        self.params = replace(params, fixed_drone=False)

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ for states (10,) or (10, N) and inputs (5,) or (5, N); real or complex.

        One real state runs on Python floats (numpy's per-call cost dominates 10 numbers), as
        the plant does; arrays (the complex-step batch) run element-wise in numpy.
        """
        if x.ndim == 1 and not np.iscomplexobj(x) and not np.iscomplexobj(u):
            xs, us = x.tolist(), np.asarray(u, dtype=float).tolist()
            qdd, _ = translational_acceleration(
                xs[0:5], xs[5:10], us[0:3], (us[3], us[4], 0.0), self.params, sqrt=math.sqrt
            )
            return np.array(xs[5:10] + list(qdd))
        zero = 0.0 * x[0]
        qdd, _ = translational_acceleration(
            x[0:5], x[5:10], (u[0], u[1], u[2]), (u[3], u[4], zero), self.params, sqrt=np.sqrt
        )
        return np.array([x[5], x[6], x[7], x[8], x[9], *qdd])

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G = ∂f/∂x (10×10) and B = ∂f/∂u (10×5) at (x, u), analytic."""
        xs, us = np.asarray(x, dtype=float).tolist(), np.asarray(u, dtype=float).tolist()
        dq, dqdot, dforce = acceleration_jacobian(
            xs[0:5], xs[5:10], us[0:3], (us[3], us[4], 0.0), self.params
        )
        G = np.zeros((10, 10))
        G[0:5, 5:10] = np.eye(5)
        G[5:10, 0:5] = dq
        G[5:10, 5:10] = dqdot
        B = np.zeros((10, 5))
        B[5:10] = dforce
        return G, B


class DisturbanceModel:
    """The 10-state model with the unknown external forces as states (an augmented EKF).

    x = [the 10 states of eq. 4.28, dFdx dFdy dFdz dFpx dFpy]: forces on drone and payload that
    the model does not know — wind drag, the weight of a wrong payload mass, a wrong damping —
    modelled as random walks ḋ = w_d and added to the inputs, ẋ[0:10] = f(x[0:10], u + d)
    (the disturbance-observer form of an EKF). ``jacobians`` returns G (15×15) and the noise
    matrix Γ (15×10) of the noise [w_u (the thesis's W, entering like u), w_d]; the estimate of
    d is a measurement of the wind's force on each body.
    """

    n_states, n_inputs = 15, 5

    def __init__(self, params: SlungParams, base=None):
        self.base = SlungModel(params) if base is None else base
        self.params = self.base.params

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ of the 15 states for inputs (5,): the 10-state dynamics under u + d; d held."""
        return np.concatenate([self.base.f(x[:10], np.asarray(u, dtype=float) + x[10:]), ZERO5])

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G = ∂f/∂x (15×15) and the noise matrix Γ (15×10) at (x, u)."""
        G, B = self.base.jacobians(x[:10], np.asarray(u, dtype=float) + x[10:])
        G_aug = np.zeros((15, 15))
        G_aug[:10, :10], G_aug[:10, 10:] = G, B
        noise = np.zeros((15, 10))
        noise[:10, :5], noise[10:, 5:] = B, np.eye(5)
        return G_aug, noise


ZERO5 = np.zeros(5)


class FreeBodiesModel:
    """The 10 states of eq. 4.28 while the cable carries no tension: two free bodies.

    ``M v̇d = Fd − M g e3`` (thrust and the drone's input forces, no tension) and, for the
    payload's horizontal motion, ``m v̇p = Fp`` in free flight (a slack cable) or
    ``m v̇p = Fp − m vp / τ`` at rest on the ground (Coulomb friction holds it;
    ``rest_time_constant`` τ; W's payload forces still let the filter follow a dragged box).
    The plant's Rayleigh damping on the relative velocity is left out: with the cable slack its
    share (b = 0.0073 N s/m) is far below the input noise. Linear: G and B are constant. The
    payload's height is no state here; the estimator takes it from the detections or the
    ground.
    """

    n_states, n_inputs = 10, 5

    def __init__(self, params: SlungParams, resting: bool, rest_time_constant: float = 0.05):
        self.params = replace(params, fixed_drone=False)
        self.resting = resting
        M, m, g = self.params.drone_mass, self.params.payload_mass, self.params.gravity
        self._gravity = np.array([0.0, 0.0, -g, 0.0, 0.0])
        G = np.zeros((10, 10))
        G[0:5, 5:10] = np.eye(5)
        B = np.zeros((10, 5))
        B[5:8, 0:3] = np.eye(3) / M
        B[8:10, 3:5] = np.eye(2) / m  # W's payload forces: a dragged payload still moves
        if resting:
            G[8, 8] = G[9, 9] = -1.0 / rest_time_constant
        self._G, self._B = G, B

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ = G x + B u + gravity on the drone."""
        return (
            self._G @ x
            + self._B @ np.asarray(u, dtype=float)
            + np.concatenate([ZERO5, self._gravity])
        )

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G (10×10) and B (10×5), constant."""
        return self._G, self._B


class PendulumModel:
    """4-state pendulum of thesis §3.1 / eq. 4.17: the drone is fixed at the origin of map."""

    n_states, n_inputs = 4, 2

    def __init__(self, params: SlungParams):
        self.params = replace(params, fixed_drone=True)

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ẋ for [xp yp vxp vyp] and payload forces [Fpx Fpy]."""
        zero = 0.0 * x[0]
        qdd, _ = translational_acceleration(
            (zero, zero, zero, x[0], x[1]),
            (zero, zero, zero, x[2], x[3]),
            (zero, zero, zero),
            (u[0], u[1], zero),
            self.params,
            sqrt=np.sqrt,
        )
        return np.array([x[2], x[3], qdd[3], qdd[4]])

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G (4×4) and B (4×2) by the complex step."""
        return complex_step_jacobians(self.f, x, u)


def complex_step_jacobians(f, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """∂f/∂x and ∂f/∂u of ``f(x, u)``, every column at once (a batch of perturbed copies)."""
    nx, nu = len(x), len(u)
    n = nx + nu
    xs = np.repeat(np.asarray(x, dtype=complex)[:, None], n, axis=1)
    us = np.repeat(np.asarray(u, dtype=complex)[:, None], n, axis=1)
    xs[np.arange(nx), np.arange(nx)] += 1j * COMPLEX_STEP
    us[np.arange(nu), nx + np.arange(nu)] += 1j * COMPLEX_STEP
    jac = np.imag(f(xs, us)) / COMPLEX_STEP
    return jac[:, :nx], jac[:, nx:]


def rk4(f, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """One RK4 step of ẋ = f(x, u) with u held."""
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return rk4_combination(x, dt, k1, k2, k3, k4)
