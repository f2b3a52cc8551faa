"""Drone + cable-suspended payload dynamics (thesis §3.2, §6.2.1), ROS-free.

Generalized coordinates q = (xd, yd, zd, xp, yp) in the ENU world frame ``map`` (z up); the
payload height follows from the rigid cable, zp = zd - h with h = sqrt(L² - Δx² - Δy²)
(thesis eq. 3.20 with z flipped to point up). Lagrange's equation with Rayleigh dissipation
(thesis eqs. 3.3, 3.22-3.30) is written in mass-matrix form

    M(q) q̈ = Q(q, q̇, u) - m c(q, q̇) J(q) - ∂U/∂q - ∂R/∂q̇,

where J = ∂zp/∂q, c = J̇ q̇ and M(q) = diag(M, M, M, m, m) + m J Jᵀ. Because M(q) is a diagonal
plus a rank-one term, it is inverted exactly with the Sherman-Morrison formula instead of a
5×5 solve: this keeps one plant and a batch of N plants on the same element-wise code.
The drone's attitude obeys Euler's rigid-body equations (thesis eqs. 6.39-6.41, written here
in the body frame with the gyroscopic term ω × Iω) and the body rates are integrated to a unit
quaternion (no small-angle Euler rates). Thrust acts along body z (thesis eq. 6.42); body
torques and thrust come from the QDrone mixing matrix (thesis eq. 6.38, see ``actuation``).

State layout (``STATE_SIZE`` rows, optionally a trailing batch axis of N columns):
    0..4   q   = xd, yd, zd, xp, yp                  [m]
    5..9   q̇   = vxd, vyd, vzd, vxp, vyp             [m/s]
    10..13 quaternion w, x, y, z (base_link → map)
    14..16 body angular velocity ωx, ωy, ωz (FLU)    [rad/s]

Every function accepts either a 1-D state (one plant: evaluated on Python floats, which is
several times faster than numpy on 17 scalars) or a 2-D (STATE_SIZE, N) state (N plants: every
line is a length-N numpy operation). The same lines of physics serve both.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
import math
from typing import Any, Sequence

import numpy as np

from .parameters import default

STATE_SIZE = 17
Q_SLICE = slice(0, 5)
QDOT_SLICE = slice(5, 10)
QUAT_SLICE = slice(10, 14)
OMEGA_SLICE = slice(14, 17)
GENERALIZED_NAMES = ("xd", "yd", "zd", "xp", "yp")


@dataclass(frozen=True)
class SlungParams:
    """Physical constants of drone + payload (thesis §6.2.1-6.2.2; defaults: ``parameters``)."""

    drone_mass: float = default("drone_mass")  # M [kg]
    payload_mass: float = default("payload_mass")  # m [kg]
    cable_length: float = default("cable_length")  # L [m]
    damping: float = default("damping")  # b [N s/m], Rayleigh, on the relative velocity
    gravity: float = default("gravity")  # g [m/s²]
    inertia_x: float = default("inertia_x")  # Ix [kg m²]
    inertia_y: float = default("inertia_y")  # Iy [kg m²]
    inertia_z: float = default("inertia_z")  # Iz [kg m²]
    fixed_drone: bool = False  # pendulum rig (thesis §3.1/§4.3.1): the drone does not move

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first parameter that is out of its physical range."""
        strictly_positive = (
            "drone_mass",
            "payload_mass",
            "cable_length",
            "gravity",
            "inertia_x",
            "inertia_y",
            "inertia_z",
        )
        for name in strictly_positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"parameter '{name}' must be a finite number > 0, got {value!r}")
        if not (math.isfinite(self.damping) and self.damping >= 0.0):
            raise ValueError(
                f"parameter 'damping' must be a finite number >= 0, got {self.damping!r}"
            )
        ix, iy, iz = self.inertia_x, self.inertia_y, self.inertia_z
        if ix + iy < iz or iy + iz < ix or iz + ix < iy:
            raise ValueError(
                "parameters 'inertia_x/y/z' violate the triangle inequality of a rigid body"
            )

    @classmethod
    def from_mapping(cls, values: dict[str, Any]) -> "SlungParams":
        """Build from a mapping holding (a superset of) the field names."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})


def _is_batch(state: np.ndarray) -> bool:
    return np.ndim(state) == 2


def _rows(state: np.ndarray) -> Sequence[Any]:
    """Rows of a state as Python floats (one plant) or length-N arrays (a batch)."""
    return state.tolist() if not _is_batch(state) else list(state)


def _sqrt_for(state: np.ndarray):
    return np.sqrt if _is_batch(state) else math.sqrt


def body_z_axis(qw, qx, qy, qz):
    """Third column of the rotation matrix of the unit quaternion (w, x, y, z)."""
    return (2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))


def translational_acceleration(
    q, qdot, drone_force, payload_force, params: SlungParams, sqrt=math.sqrt
):
    """Generalized accelerations q̈ and cable tension from thesis eqs. 3.26-3.30.

    ``q``, ``qdot``: the five generalized coordinates / velocities (floats or length-N arrays).
    ``drone_force``: external force on the drone in ``map`` (thrust and disturbances), 3 items [N].
    ``payload_force``: direct force on the payload in ``map`` (Fpx, Fpy and optionally a vertical
    part), 3 items [N]. Gravity and damping are added here.
    Returns ``(qddot, tension)``: five accelerations [m/s²] and the cable tension [N]
    (negative: the rigid cable would have to push, i.e. it would really be slack).
    """
    xd, yd, zd, xp, yp = q
    vxd, vyd, vzd, vxp, vyp = qdot
    big_m, small_m, b, g = params.drone_mass, params.payload_mass, params.damping, params.gravity
    inv_big_m = 0.0 if params.fixed_drone else 1.0 / big_m
    inv_small_m = 1.0 / small_m

    dx = xp - xd
    dy = yp - yd
    h = sqrt(
        params.cable_length * params.cable_length - dx * dx - dy * dy
    )  # drone height above payload
    inv_h = 1.0 / h
    dvx = vxp - vxd
    dvy = vyp - vyd
    dvz = (dx * dvx + dy * dvy) * inv_h  # żp - żd (thesis eq. 3.21)
    jx = dx * inv_h  # J = ∂zp/∂q = (-jx, -jy, 1, jx, jy)
    jy = dy * inv_h
    curvature = (dvx * dvx + dvy * dvy + dvz * dvz) * inv_h  # c = J̇ q̇

    # Real forces on each body: gravity, Rayleigh damping -∂R/∂v on v_rel = v_p - v_d, inputs.
    drone_fx = drone_force[0] + b * dvx
    drone_fy = drone_force[1] + b * dvy
    drone_fz = drone_force[2] + b * dvz - big_m * g
    pay_fx = payload_force[0] - b * dvx
    pay_fy = payload_force[1] - b * dvy
    pay_fz = payload_force[2] - b * dvz - small_m * g
    pay_fz_eff = pay_fz - small_m * curvature  # the m c J term moved to the right-hand side

    # Generalized forces r_i = Σ F · ∂r/∂q_i.
    r0 = drone_fx - pay_fz_eff * jx
    r1 = drone_fy - pay_fz_eff * jy
    r2 = drone_fz + pay_fz_eff
    r3 = pay_fx + pay_fz_eff * jx
    r4 = pay_fy + pay_fz_eff * jy

    # Sherman-Morrison: (D + m J Jᵀ)⁻¹ r = D⁻¹r - D⁻¹J λ, λ = m JᵀD⁻¹r / (1 + m JᵀD⁻¹J).
    j_sq = jx * jx + jy * jy
    jt_dinv_r = inv_big_m * (r2 - jx * r0 - jy * r1) + inv_small_m * (jx * r3 + jy * r4)
    jt_dinv_j = inv_big_m * (j_sq + 1.0) + inv_small_m * j_sq
    lam = small_m * jt_dinv_r / (1.0 + small_m * jt_dinv_j)
    a0 = inv_big_m * (r0 + jx * lam)
    a1 = inv_big_m * (r1 + jy * lam)
    a2 = inv_big_m * (r2 - lam)
    a3 = inv_small_m * (r3 - jx * lam)
    a4 = inv_small_m * (r4 - jy * lam)

    # Tension: project the payload's constraint force m a_p - F_p on the unit vector to the drone.
    apz = a2 - jx * a0 - jy * a1 + jx * a3 + jy * a4 + curvature
    inv_len = 1.0 / params.cable_length
    tension = (
        (small_m * a3 - pay_fx) * (-dx)
        + (small_m * a4 - pay_fy) * (-dy)
        + (small_m * apz - pay_fz) * h
    ) * inv_len
    return (a0, a1, a2, a3, a4), tension


def _inverse_mass_times(r, jx, jy, inv_big_m, inv_small_m, small_m):
    """Return (D + m J Jᵀ)⁻¹ r by Sherman-Morrison, J = (−jx, −jy, 1, jx, jy)."""
    r0, r1, r2, r3, r4 = r
    jt_dinv_r = inv_big_m * (r2 - jx * r0 - jy * r1) + inv_small_m * (jx * r3 + jy * r4)
    jt_dinv_j = inv_big_m * (jx * jx + jy * jy + 1.0) + inv_small_m * (jx * jx + jy * jy)
    lam = small_m * jt_dinv_r / (1.0 + small_m * jt_dinv_j)
    return (
        inv_big_m * (r0 + jx * lam),
        inv_big_m * (r1 + jy * lam),
        inv_big_m * (r2 - lam),
        inv_small_m * (r3 - jx * lam),
        inv_small_m * (r4 - jy * lam),
    )


def acceleration_jacobian(q, qdot, drone_force, payload_force, params: SlungParams):
    """∂q̈/∂q, ∂q̈/∂q̇ (5×5 each) and ∂q̈/∂(F_d, F_px, F_py) (5×5) of ``translational_acceleration``.

    Analytic, on Python floats (the EKF's G and B, thesis eqs. 4.5-4.6): differentiating
    M(q) q̈ = r(q, q̇, F) gives M dq̈ = dr − dM q̈ with dM = m (dJ Jᵀ + J dJᵀ); each direction is
    one Sherman-Morrison solve. The coordinates enter only through Δx = xp − xd and Δy = yp − yd
    (and zd not at all), the velocities only through their differences, which halves the work.
    The tests check it against the complex step of ``translational_acceleration`` itself.
    """
    xd, yd, zd, xp, yp = q
    vxd, vyd, vzd, vxp, vyp = qdot
    big_m, small_m, b = params.drone_mass, params.payload_mass, params.damping
    inv_big_m = 0.0 if params.fixed_drone else 1.0 / big_m
    inv_small_m = 1.0 / small_m
    dx, dy = xp - xd, yp - yd
    h = math.sqrt(params.cable_length * params.cable_length - dx * dx - dy * dy)
    inv_h = 1.0 / h
    jx, jy = dx * inv_h, dy * inv_h
    dvx, dvy = vxp - vxd, vyp - vyd
    dvz = jx * dvx + jy * dvy
    c = (dvx * dvx + dvy * dvy + dvz * dvz) * inv_h
    pfz = payload_force[2] - b * dvz - small_m * params.gravity
    pe = pfz - small_m * c
    r = (
        drone_force[0] + b * dvx - pe * jx,
        drone_force[1] + b * dvy - pe * jy,
        drone_force[2] + b * dvz - big_m * params.gravity + pe,
        payload_force[0] - b * dvx + pe * jx,
        payload_force[1] - b * dvy + pe * jy,
    )
    acc = _inverse_mass_times(r, jx, jy, inv_big_m, inv_small_m, small_m)
    j_dot_a = -jx * acc[0] - jy * acc[1] + acc[2] + jx * acc[3] + jy * acc[4]

    # geometry: ∂jx/∂Δx = (1 + jx²)/h, ∂jx/∂Δy = ∂jy/∂Δx = jx jy/h, ∂jy/∂Δy = (1 + jy²)/h; ∂h/∂Δx =
    # −jx
    columns = []
    for djx, djy, dh, ddvx, ddvy, dforce in (
        ((1.0 + jx * jx) * inv_h, jx * jy * inv_h, -jx, 0.0, 0.0, (0.0,) * 5),  # Δx
        (jx * jy * inv_h, (1.0 + jy * jy) * inv_h, -jy, 0.0, 0.0, (0.0,) * 5),  # Δy
        (0.0, 0.0, 0.0, 1.0, 0.0, (0.0,) * 5),  # Δvx
        (0.0, 0.0, 0.0, 0.0, 1.0, (0.0,) * 5),  # Δvy
        *((0.0, 0.0, 0.0, 0.0, 0.0, tuple(float(i == k) for i in range(5))) for k in range(5)),
    ):
        ddvz = djx * dvx + djy * dvy + jx * ddvx + jy * ddvy
        dc = (2.0 * (dvx * ddvx + dvy * ddvy + dvz * ddvz) - c * dh) * inv_h
        dpe = -b * ddvz - small_m * dc
        dr = (
            dforce[0] + b * ddvx - dpe * jx - pe * djx,
            dforce[1] + b * ddvy - dpe * jy - pe * djy,
            dforce[2] + b * ddvz + dpe,
            dforce[3] - b * ddvx + dpe * jx + pe * djx,
            dforce[4] - b * ddvy + dpe * jy + pe * djy,
        )
        dj_dot_a = -djx * acc[0] - djy * acc[1] + djx * acc[3] + djy * acc[4]
        dm_a = (
            small_m * (-djx * j_dot_a - jx * dj_dot_a),
            small_m * (-djy * j_dot_a - jy * dj_dot_a),
            small_m * dj_dot_a,
            small_m * (djx * j_dot_a + jx * dj_dot_a),
            small_m * (djy * j_dot_a + jy * dj_dot_a),
        )
        columns.append(
            _inverse_mass_times(
                tuple(a - m_ for a, m_ in zip(dr, dm_a)), jx, jy, inv_big_m, inv_small_m, small_m
            )
        )
    d_dx, d_dy, d_dvx, d_dvy = columns[:4]
    zero = (0.0,) * 5
    neg = lambda col: tuple(-v for v in col)  # noqa: E731
    dq = np.array([neg(d_dx), neg(d_dy), zero, d_dx, d_dy]).T
    dqdot = np.array([neg(d_dvx), neg(d_dvy), zero, d_dvx, d_dvy]).T
    dforce = np.array(columns[4:]).T
    return dq, dqdot, dforce


def drone_driven_acceleration(
    s: Sequence[Any], thrust, drone_force_ext, payload_force, params: SlungParams, sqrt
) -> tuple[tuple[Any, ...], Any]:
    """q̈ and the cable tension at the rows ``s`` with the thrust along body z (eq. 6.42).

    ``drone_force_ext`` and ``payload_force`` (3 items each) are external forces in map [N].
    """
    zbx, zby, zbz = body_z_axis(s[10], s[11], s[12], s[13])
    drone_force = (
        thrust * zbx + drone_force_ext[0],
        thrust * zby + drone_force_ext[1],
        thrust * zbz + drone_force_ext[2],
    )
    return translational_acceleration(
        (s[0], s[1], s[2], s[3], s[4]),  # tuples, not slices: no allocation when compiled
        (s[5], s[6], s[7], s[8], s[9]),
        drone_force,
        payload_force,
        params,
        sqrt,
    )


def derivative_rows(
    s: Sequence[Any], thrust, torque, drone_force_ext, payload_force, params: SlungParams, sqrt
) -> tuple[tuple[Any, ...], Any]:
    """ẋ as a tuple of rows, and the cable tension, from the rows ``s`` of a state."""
    qdd, tension = drone_driven_acceleration(
        s, thrust, drone_force_ext, payload_force, params, sqrt
    )
    dquat, domega = attitude_derivative(s, torque, params)
    return (
        (s[5], s[6], s[7], s[8], s[9])
        + (qdd[0], qdd[1], qdd[2], qdd[3], qdd[4])
        + (dquat[0], dquat[1], dquat[2], dquat[3])
        + (domega[0], domega[1], domega[2])
    ), tension


def attitude_derivative(s: Sequence[Any], torque, params: SlungParams):
    """Return (q̇, ω̇): the quaternion kinematics and Euler's equations (thesis eqs. 6.39-6.41).

    ``s`` holds the state rows (10..13 quaternion, 14..16 body rates); the drone held fixed (the
    rig) does not turn.
    """
    qw, qx, qy, qz = s[10], s[11], s[12], s[13]
    wx, wy, wz = s[14], s[15], s[16]
    if params.fixed_drone:
        zero = 0.0 * wx
        dquat: tuple[Any, ...] = (zero, zero, zero, zero)
        domega: tuple[Any, ...] = (zero, zero, zero)
    else:
        dquat = (
            -0.5 * (qx * wx + qy * wy + qz * wz),
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy + qz * wx - qx * wz),
            0.5 * (qw * wz + qx * wy - qy * wx),
        )
        ix, iy, iz = params.inertia_x, params.inertia_y, params.inertia_z
        domega = (
            (torque[0] - (iz - iy) * wy * wz) / ix,
            (torque[1] - (ix - iz) * wz * wx) / iy,
            (torque[2] - (iy - ix) * wx * wy) / iz,
        )
    return dquat, domega


def state_derivative(
    state: np.ndarray, thrust, torque, drone_force_ext, payload_force, params: SlungParams
) -> tuple[np.ndarray, Any]:
    """ẋ of the full state (module docstring) and the cable tension.

    ``thrust`` [N] acts along body z (thesis eq. 6.42); ``torque`` (τx, τy, τz) [N m] in
    base_link (thesis eqs. 6.39-6.41); ``drone_force_ext`` and ``payload_force`` (3 items each)
    in map [N]. In the fixed-drone rig the drone does not move and its attitude is frozen.
    """
    rows, tension = derivative_rows(
        _rows(state), thrust, torque, drone_force_ext, payload_force, params, _sqrt_for(state)
    )
    return np.array(rows), tension


def rk4_rows(x0, dt, thrust, torque, drone_force_ext, payload_force, params, sqrt):
    """One classical Runge-Kutta step of 17 rows, inputs held; the quaternion renormalized.

    Returns the new rows and the cable tension at the start of the step. On Python floats
    (one vehicle, ``math.sqrt``); compiled for the simulator's kernels
    (``slung_sim.core.dynamics_kernels``).
    """
    inputs = (thrust, torque, drone_force_ext, payload_force, params, sqrt)
    k1, tension = derivative_rows(x0, *inputs)
    k2, _ = derivative_rows(advanced(x0, 0.5 * dt, k1), *inputs)
    k3, _ = derivative_rows(advanced(x0, 0.5 * dt, k2), *inputs)
    k4, _ = derivative_rows(advanced(x0, dt, k3), *inputs)
    return renormalize_quaternion(rk4_combined(x0, dt, k1, k2, k3, k4), sqrt), tension


def renormalize_quaternion(rows, sqrt):
    """Divide the quaternion rows 10-13 by their norm, in place; return ``rows``.

    After an RK4 step of the taut state (``rk4_rows``) and of the slack cable's free state
    (``slung_sim.core.cable.free_rk4_step``); compiles with numba.
    """
    norm = sqrt(
        rows[10] * rows[10] + rows[11] * rows[11] + rows[12] * rows[12] + rows[13] * rows[13]
    )
    for i in range(10, 14):
        rows[i] = rows[i] / norm
    return rows


def advanced(x, h, k):
    """Return x + h k item by item (a list; the simulator's kernels have an array twin)."""
    return [a + h * b for a, b in zip(x, k)]


def rk4_combination(x, dt, k1, k2, k3, k4):
    """Return x + dt/6 (k1 + 2 k2 + 2 k3 + k4): classical RK4's step, the one place it is written.

    Of floats or numpy arrays alike (the estimator's models); the simulator's kernels compile
    it and apply it row by row (``slung_sim.core.dynamics_kernels``).
    """
    return x + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


def rk4_combined(x0, dt, k1, k2, k3, k4):
    """Return ``rk4_combination`` item by item (a list; the kernels have array twins)."""
    return [rk4_combination(x, dt, a, b, c, d) for x, a, b, c, d in zip(x0, k1, k2, k3, k4)]


def cable_height(dx, dy, length, sqrt):
    """H = zd - zp = sqrt(L² - Δx² - Δy²) [m] of a taut cable (thesis eq. 3.20).

    ``dx``, ``dy``: the payload's offset from the drone (floats or arrays, with the matching
    ``sqrt``); compiles with numba.
    """
    return sqrt(length * length - dx * dx - dy * dy)


def cable_swing(dx, dy, height, sqrt, atan2):
    """Angle of a taut cable from the downward vertical [rad], from its offsets and H."""
    return atan2(sqrt(dx * dx + dy * dy), height)


def payload_height_below_drone(state: np.ndarray, params: SlungParams):
    """H = zd - zp = sqrt(L² - Δx² - Δy²) [m] (thesis eq. 3.20) of a state."""
    s = _rows(state)
    return cable_height(s[3] - s[0], s[4] - s[1], params.cable_length, _sqrt_for(state))


def payload_position(state: np.ndarray, params: SlungParams) -> np.ndarray:
    """Payload position (xp, yp, zp) in map [m]."""
    return np.array([state[3], state[4], state[2] - payload_height_below_drone(state, params)])


def payload_vertical(s, length, sqrt):
    """Return the payload's height zp and vertical speed żp, cable taut (thesis eqs. 3.20-3.21).

    ``s``: the state's rows (scalars, or (N,) rows with numpy's ``sqrt``). Compiles with numba.
    """
    dx, dy = s[3] - s[0], s[4] - s[1]
    h = cable_height(dx, dy, length, sqrt)
    return s[2] - h, s[7] + (dx * (s[8] - s[5]) + dy * (s[9] - s[6])) / h


def payload_velocity(state: np.ndarray, params: SlungParams) -> np.ndarray:
    """Payload velocity (ẋp, ẏp, żp) in map [m/s] (thesis eq. 3.21)."""
    _, vzp = payload_vertical(_rows(state), params.cable_length, _sqrt_for(state))
    return np.array([state[8], state[9], vzp])


def swing_angle(state: np.ndarray, params: SlungParams):
    """Angle between the cable and the world -z axis [rad] (0 when hanging straight down)."""
    h = payload_height_below_drone(state, params)
    dx, dy = state[3] - state[0], state[4] - state[1]
    return cable_swing(dx, dy, h, np.sqrt, np.arctan2)


def mechanical_energy(state: np.ndarray, params: SlungParams):
    """Total mechanical energy T + U [J]: both bodies' translation, drone rotation, gravity."""
    vp = payload_velocity(state, params)
    zp = payload_position(state, params)[2]
    vd = state[QDOT_SLICE][:3]
    w = state[OMEGA_SLICE]
    kinetic = 0.5 * params.drone_mass * np.sum(
        vd * vd, axis=0
    ) + 0.5 * params.payload_mass * np.sum(vp * vp, axis=0)
    if not params.fixed_drone:
        kinetic = kinetic + 0.5 * (
            params.inertia_x * w[0] ** 2
            + params.inertia_y * w[1] ** 2
            + params.inertia_z * w[2] ** 2
        )
    potential = params.gravity * (params.drone_mass * state[2] + params.payload_mass * zp)
    if params.fixed_drone:
        potential = potential - params.gravity * params.drone_mass * state[2]
    return kinetic + potential


def initial_state(
    drone_position=(0.0, 0.0, 1.1),
    payload_offset=(0.0, 0.0),
    drone_velocity=(0.0, 0.0, 0.0),
    payload_relative_velocity=(0.0, 0.0),
    quaternion=(1.0, 0.0, 0.0, 0.0),
    angular_velocity=(0.0, 0.0, 0.0),
    batch: int | None = None,
) -> np.ndarray:
    """Return a state vector (or (STATE_SIZE, batch) copies) from physical quantities.

    ``payload_offset`` is the payload's horizontal position relative to the drone (Δx, Δy) [m];
    ``payload_relative_velocity`` its horizontal velocity relative to the drone [m/s].
    """
    xd, yd, zd = drone_position
    vx, vy, vz = drone_velocity
    quat = np.asarray(quaternion, dtype=float)
    quat = quat / np.linalg.norm(quat)
    state = np.array(
        [
            xd,
            yd,
            zd,
            xd + payload_offset[0],
            yd + payload_offset[1],
            vx,
            vy,
            vz,
            vx + payload_relative_velocity[0],
            vy + payload_relative_velocity[1],
            *quat,
            *angular_velocity,
        ],
        dtype=float,
    )
    if batch is not None:
        state = np.repeat(state[:, None], batch, axis=1)
    return state
