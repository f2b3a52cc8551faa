#!/usr/bin/env python3
"""Benchmark (not a test): one EKF predict + update against filterpy's.

One EKF predict (van Loan over 5 ms, analytic Jacobians, RK4) plus one pose update of the 10-state
model, and filterpy's ExtendedKalmanFilter doing the same matrix work
(given the same A, Q, H, R) in the same run. Then the estimator's whole stream of one hover
second (inputs at 1 kHz, poses at 100 Hz) through the augmented filter without and with the
accelerometer (``ekf.accel_noise``, samples every ``accel_interval``): the share of one core the
``ekf`` node needs in real time.

Run: ``make bench`` or ``source tools/env.sh && python bench/ekf.py``.
"""

from __future__ import annotations

from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
import numpy as np
from timing import best_of

from slung_estimation.core.config import DISTURBANCE_NOISE, OUTDOOR
from slung_estimation.core.ekf import ExtendedKalmanFilter, van_loan
from slung_estimation.core.estimator import SlungEstimator
from slung_estimation.core.measurements import H_POSE
from slung_estimation.core.models import SlungModel
from slung_estimation.core.settings import EstimatorConfig
from slung_model.dynamics import SlungParams


def main() -> None:
    model = SlungModel(SlungParams())
    x0 = np.array([0.0, 0.0, 1.3, 0.1, -0.05, 0.0, 0.0, 0.0, 0.1, 0.0])
    u = np.array([0.1, -0.1, 12.5, 0.0, 0.0])
    Qu = np.diag([4.9e-3, 4.9e-3, 4.9e-3, 1.44e-2, 1.44e-2])
    R = np.eye(3) * 1e-6
    ours = ExtendedKalmanFilter(model, x0, np.eye(10) * 1e-3, Qu)

    def step_ours():
        ours.predict(u, 0.005)
        ours.update(ours.x[:3] + 1e-4, ours.x[:3], H_POSE, R, gate=False)

    G, B = model.jacobians(x0, u)
    A, Qk = van_loan(G, B, Qu, 0.005)
    ref = FilterpyEKF(dim_x=10, dim_z=3)
    ref.x, ref.P, ref.F, ref.Q = x0.copy(), np.eye(10) * 1e-3, A, Qk

    def step_filterpy():
        ref.predict()
        ref.update(ref.x[:3] + 1e-4, lambda x: H_POSE, lambda x: H_POSE @ x, R=R)

    t_ours = best_of(step_ours, number=300)
    t_jac = best_of(lambda: model.jacobians(x0, u), number=300)
    t_vl = best_of(lambda: van_loan(G, B, Qu, 0.005), number=300)
    t_ref = best_of(step_filterpy, number=300)
    print("| what | per call |\n|---|---|")
    print(
        f"| slung EKF predict (Jacobians + van Loan + RK4) + pose update | {t_ours * 1e3:.3f} ms |"
    )
    print(f"|   of which the analytic Jacobians G, B | {t_jac * 1e3:.3f} ms |")
    print(f"|   of which van Loan (expm of 20x20) | {t_vl * 1e3:.3f} ms |")
    print(
        f"| filterpy EKF predict + update with A, Q given (no linearization) | {t_ref * 1e3:.3f} "
        "ms |"
    )
    print(
        f"| ratio slung / filterpy | {t_ours / t_ref:.1f}x (slung also linearizes and "
        "discretizes) |"
    )

    accel = tuple(OUTDOOR["accel_noise"])
    cases = (
        ("without the accelerometer", (), EstimatorConfig.accel_interval),
        (f"with it every {EstimatorConfig.accel_interval * 1e3:g} ms", accel, None),
        ("with it at every sample (1 kHz)", accel, 0.0),
    )
    for name, accel_noise, interval in cases:
        seconds = stream_seconds(accel_noise, interval)
        print(
            f"| augmented filter, one second of hover data, {name} | "
            f"{seconds * 1e3:.1f} ms ({seconds * 100:.1f} % of a core) |"
        )


def stream_seconds(accel_noise: tuple, interval: float | None, seconds: float = 2.0) -> float:
    """Return the wall time per second of a hover stream through the augmented estimator."""
    config = EstimatorConfig(
        disturbance_noise=DISTURBANCE_NOISE,
        accel_noise=accel_noise,
        detection_timeout=0.0,
        accel_interval=EstimatorConfig.accel_interval if interval is None else interval,
    )
    hover = (config.params.drone_mass + config.params.payload_mass) * config.params.gravity
    throttle = [hover / (4 * config.kf)] * 4
    steps = int(seconds * 1000)

    def stream():
        est = SlungEstimator(config, np.array([0.0, 0.0, 1.3, 0.0, 0.0, 0, 0, 0, 0, 0]))
        for k in range(steps):
            t = k * 1_000_000
            est.add_input(t, throttle, [1.0, 0.0, 0.0, 0.0])
            est.add_acceleration(t, [0.0, 0.0, 0.0])
            if k % 10 == 0:
                est.add_pose(t, [0.0, 0.0, 1.3])
            est.process()
        est.process(flush=True)

    return best_of(stream, repeats=3, number=1) / seconds


if __name__ == "__main__":
    main()
