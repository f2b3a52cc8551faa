"""The drone-state filter (poses + accelerometer) and the LQI's gains, on their linear models.

- The filter's α-β correction is stable for every time between poses, a 5 s outage included
  (eigenvalues of its error recursion inside the unit circle), and the first pose after a gap
  moves the state toward it, never past it.
- Outdoors its bandwidth is bounded by its poses' delay, and on delayed poses it converges.
- The LQI's full gain, its drone-only gain and every blend the hand-over passes through are
  stable on the drone + pendulum + attitude-loop model with the payload hanging (eigenvalues of
  the closed loop in the left half-plane): drone-only control still flies a payload.
- Through failsafe steps (no pose) the LQI's drone state follows the IMU's kinematics.
- The LQI's vertical loop follows a moving setpoint (terrain following) as its linear loop says.
"""

from __future__ import annotations

import numpy as np
import pytest

from slung_control.core.config import (
    DELAYED_FILTER_PHASE,
    build_config,
    controller_parameters,
    drone_filter,
)
from slung_control.core.feedback import DroneStateFilter
from slung_control.core.lqi import SETPOINT_RATE_TIME, LqiController
from slung_model.parameters import resolve_parameters

MS = 1_000_000


@pytest.mark.parametrize("span", [0.001, 0.01, 0.05, 0.1, 0.5, 5.0])
def test_the_correction_is_stable_for_any_time_between_poses(span):
    """Error recursion of a constant-velocity α-β filter: [e, ė] → inside the unit circle."""
    alpha, beta = DroneStateFilter(15.0, 0.02).gains(span)
    # predict over span, then correct with the residual r = −e (the pose is the truth)
    predict = np.array([[1.0, span], [0.0, 1.0]])
    correct = np.array([[1.0 - alpha, 0.0], [-beta / span, 1.0]])
    radius = max(abs(np.linalg.eigvals(correct @ predict)))
    assert radius < 1.0, (alpha, beta, radius)
    assert 0.0 < alpha <= 1.0 and 0.0 < beta <= alpha


def test_the_first_pose_after_an_outage_moves_the_state_toward_it_not_past_it():
    f = DroneStateFilter(15.0, 0.0)
    f.add_pose(0, [0.0, 0.0, 1.0])
    for k in range(5001):  # 5 s without poses, a 0.02 m/s² accelerometer bias: it drifts
        f.predict(k * MS, 0.001, np.array([0.02, 0.0, 0.0]))
    drifted = f.position[0]
    f.add_pose(5000 * MS, [0.0, 0.0, 1.0])
    f.predict(5001 * MS, 0.001, np.zeros(3))
    assert drifted > 0.2
    assert 0.0 <= f.position[0] < drifted


def test_outdoors_the_filter_waits_for_the_estimate_and_its_bandwidth_follows_the_wait():
    p = resolve_parameters(controller_parameters("io"), {"sensing": "outdoor"}, "controller")
    got = drone_filter(p)
    assert got["pose_wait"] == p["estimate_delay"]
    assert got["velocity_bandwidth"] * got["pose_wait"] == pytest.approx(DELAYED_FILTER_PHASE)
    lab = drone_filter(resolve_parameters(controller_parameters("io"), {}, "controller"))
    assert lab["velocity_bandwidth"] == p["velocity_bandwidth"]


def test_on_poses_150_ms_late_the_outdoor_filter_follows_a_moving_drone():
    """A drone at 1 m/s² for 2 s, poses at 20 Hz with 1 cm noise applied 0.15 s late."""
    p = resolve_parameters(controller_parameters("io"), {"sensing": "outdoor"}, "controller")
    p["mode"] = "io"
    c = build_config(p)
    f = DroneStateFilter(c.velocity_bandwidth, c.pose_wait, 0.001)
    rng = np.random.default_rng(0)
    errors = []
    for k in range(4000):
        t = k * 0.001
        a = 1.0 if t < 2.0 else -1.0
        truth = 0.5 * t * t if t < 2.0 else 2.0 + 2.0 * (t - 2.0) - 0.5 * (t - 2.0) ** 2
        if k % 50 == 0:
            f.add_pose(k * MS, [truth + rng.normal(0.0, 0.01), 0.0, 1.0])
        f.predict(k * MS, 0.001, np.array([a + rng.normal(0.0, 0.05), 0.0, 0.0]))
        if f.position is not None and t > 1.0:
            errors.append(f.position[0] - truth)
    assert np.sqrt(np.mean(np.square(errors))) < 0.01
    assert max(abs(e) for e in errors) < 0.03


def closed_loop(model, full, drone_only, alpha: float) -> np.ndarray:
    """Return the axis with the payload under the blended law of ``LqiController._axis``.

    States [x_d, v_d, r, ṙ, θ, q, ξ]; ξ integrates x_d + α r, the law's position error.
    """
    A, B = model.matrices(payload=True)
    A = A.copy()
    A[6, 2] = alpha
    gain = np.array(
        [
            alpha * full[0] + (1 - alpha) * drone_only[0],
            alpha * full[1] + (1 - alpha) * drone_only[1],
            alpha * full[2],
            alpha * full[3],
            alpha * full[4] + (1 - alpha) * drone_only[2],
            alpha * full[5] + (1 - alpha) * drone_only[3],
            alpha * full[6] + (1 - alpha) * drone_only[4],
        ]
    )
    return A - B @ gain[None, :]


@pytest.mark.parametrize("cable_length", [0.5, 1.0, 1.5, 2.5])
def test_every_blend_of_the_lqi_gains_is_stable_with_the_payload(cable_length):
    p = resolve_parameters(
        controller_parameters("lqi"), {"cable_length": cable_length}, "controller"
    )
    p["mode"] = "lqi"
    lqi = LqiController(build_config(p))
    for model, (full, drone_only) in zip(lqi.models, lqi.gains):
        for alpha in np.linspace(0.0, 1.0, 21):
            poles = np.linalg.eigvals(closed_loop(model, full, drone_only, alpha))
            assert poles.real.max() < 0.0, (alpha, poles)


def test_the_lqi_carries_its_drone_state_through_failsafe_steps():
    """Poses stop for 1 s while the drone accelerates at 0.5 m/s²; the failsafe steps carry it.

    At the end of the gap the filter's position and velocity are the kinematics' ½ a t² and a t
    from the IMU alone; a state frozen at the gap's start would be 0.25 m and 0.5 m/s behind.
    """
    p = resolve_parameters(controller_parameters("lqi"), {}, "controller")
    p["mode"] = "lqi"
    lqi = LqiController(build_config(p))
    level, g = [1.0, 0.0, 0.0, 0.0], lqi.config.gravity
    rest = [0.0, 0.0, g]
    lqi.on_pose(0, [0.0, 0.0, 1.0])
    for k in range(1, 1001):  # hover on poses at 100 Hz, 1 s
        if k % 10 == 0:
            lqi.on_pose(k * MS, [0.0, 0.0, 1.0])
        lqi.step(k * MS, (0.0, 0.0, 1.0), level, [0.0, 0.0, 0.0], rest)
    a = 0.5
    for k in range(1001, 2001):  # no pose: failsafe steps, the IMU feels the acceleration
        lqi.propagate(k * MS, level, [a, 0.0, g])
    elapsed = 1.0
    assert lqi.drone.position[0] == pytest.approx(0.5 * a * elapsed**2, abs=2e-3)
    assert lqi.drone.velocity[0] == pytest.approx(a * elapsed, abs=2e-3)


def test_the_lqi_vertical_tracks_a_moving_setpoint_as_its_linear_loop_predicts():
    """A setpoint 5 cm × sin(2 t), a mound every 3 m at 1 m/s, on the lumped mass.

    The loop F = −k_z e − k_v (v − ṙ) − k_ξ ∫e with ṙ the setpoint's first-order derivative
    (τ) gives e / r = (k_v s (H − 1) − m s²) / (m s² + k_v s + k_z + k_ξ / s), H = 1 / (1 + τ s):
    the flown error's amplitude is that, and under the half of what the velocity alone left.
    """
    p = resolve_parameters(controller_parameters("lqi"), {}, "controller")
    p["mode"] = "lqi"
    lqi = LqiController(build_config(p))
    mass, (kz, kv, ki), dt = lqi.config.total_mass, lqi.vertical, lqi.dt
    lqi.drone.position, lqi.drone.velocity = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    z, v, omega, amplitude = 1.0, 0.0, 2.0, 0.05
    errors = []
    for k in range(20000):
        t = k * dt
        setpoint = 1.0 + amplitude * np.sin(omega * t)
        lqi.drone.position[2], lqi.drone.velocity[2] = z, v
        force, _ = lqi._vertical(setpoint)
        v += force / mass * dt
        z += v * dt
        if t > 10.0:
            errors.append(z - setpoint)
    s = 1j * omega
    lag = 1.0 / (1.0 + SETPOINT_RATE_TIME * s)
    loop = mass * s * s + kv * s + kz + ki / s
    expected = abs((kv * s * (lag - 1.0) - mass * s * s) / loop) * amplitude
    velocity_alone = abs((-kv * s - mass * s * s) / loop) * amplitude
    flown = np.sqrt(2.0) * np.sqrt(np.mean(np.square(errors)))
    assert flown == pytest.approx(expected, rel=0.05)
    assert flown < 0.5 * velocity_alone
