"""``slung tune-ekf BAG...``: the EKF's noise fitted to recorded runs: R measured, W by NEES.

W (thesis eq. 4.34, ``ekf.input_noise``) is the variance of the unmodelled forces on drone and
payload; with too large a W the covariance P is larger than the error, with too small a W smaller.
A consistent filter has the normalized estimation error squared NEES = eᵀP⁻¹e (e: estimate −
truth, 10 states) inside the χ²(10) 95 % bound for about 95 % of its estimates. The fit keeps
the ratios of the five inputs of the given W and scales them by one factor s: the share inside the
bound grows with s, so a bisection on log s finds the s whose share over the training bags is the
target (95 %). R (eq. 4.32: ``pose_noise``, ``payload_noise``) needs no search: each sensor's
error against the recorded truth is in the bags, so R is its mean square per axis (a bias
included: the filter can only treat it as noise), inflated for the errors' correlation in time
(``measured_noise``). W is fitted with that R, since the share
depends on both. The bags are replayed through the same ``front_end`` as ``slung replay`` and the
``ekf`` node, with every other parameter as recorded; held-out bags (``--test``) report how the
fitted W does on runs it has not seen, beside the W it started from. The result is a parameters
file the ``ekf`` node loads (``--ros-args --params-file``).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
import math
import pathlib
from typing import Any

import numpy as np
import yaml

from slung_analysis.core.series import RunSeries, estimate_series, load_series
from slung_analysis.core.summary import nees_inside_pct, nees_values
from slung_analysis.replay import feed, is_estimator_input, plan_replay
from slung_bringup.core.bagio import read_raw, typestore
from slung_estimation.core.config import EKF_PARAMETERS, RING_BINS, front_end
from slung_estimation.core.measurements import (
    acceleration_in_map,
    payload_relative,
    period_ending_at,
    thrust_in_map,
)
from slung_estimation.core.models import SlungModel
from slung_estimation.core.quantization import (
    RingQuantization,
    normal_quadrature,
    ring_coordinate,
)
from slung_model.dynamics import SlungParams
from slung_model.rotations import rotation_matrix
from slung_ros.stamps import from_time_msg

TARGET_PCT = 95.0


@dataclass
class RecordedRun:
    """A bag's estimator inputs (decoded once), its truth and its recorded ekf parameters."""

    name: str
    messages: list[tuple[str, Any]]
    series: RunSeries
    ekf: dict[str, Any]
    errors: dict[str, np.ndarray] | None = field(default=None, repr=False)  # sensor_errors'


def load_run(bag: pathlib.Path, overrides: dict | None = None) -> RecordedRun:
    """Decode the estimator inputs and the truth of ``bag``; its ekf parameters + ``overrides``."""
    store = typestore()
    messages = [
        (msgtype, store.deserialize_cdr(raw, msgtype))
        for topic, msgtype, _, raw in read_raw(bag)
        if is_estimator_input(topic, msgtype)
    ]
    ekf = plan_replay(bag, dict(overrides or {}), {}).ekf
    return RecordedRun(str(bag), messages, load_series(bag), ekf)


def sensor_errors(run: RecordedRun) -> dict[str, np.ndarray]:
    """Return each sensor's errors against the truth, and where each detection sat in the rings.

    ``pose``: mocap (n, 3); ``payload``: detection x, y in world axes (m, 2); ``ring``: the true
    payload's ring coordinate (m,, ``quantization.ring_coordinate``); ``spacing``: the ring
    spacing at its range [m] (m,); ``axis``: the drone's x axis in world x, y (m, 2); ``base_x``:
    the detection's base-x error [m] (m,). The messages go by in the bag's order; a detection
    (``base_link``) is turned to world axes with the attitude the front end holds at its stamp
    (``EstimatorFrontEnd.attitude_at``), as the filter does. Invalid detections carry no
    measurement and are left out. Computed once per run and kept on it (R, the ring table and
    its noise all read them).
    """
    if run.errors is None:
        run.errors = _sensor_errors(run)
    return run.errors


def _sensor_errors(run: RecordedRun) -> dict[str, np.ndarray]:
    attitudes = front_end(run.ekf)  # only its IMU attitudes are used
    mount = run.ekf["lidar_mount_offset"]
    poses, detections, rotations = [], [], []
    for msgtype, m in run.messages:
        stamp = from_time_msg(m.header.stamp)
        if msgtype == "sensor_msgs/msg/Imu":
            q = m.orientation
            attitudes.on_imu(stamp, (q.w, q.x, q.y, q.z))
        elif msgtype == "geometry_msgs/msg/PoseStamped":
            p = m.pose.position
            poses.append((stamp * 1e-9, p.x, p.y, p.z))
        elif msgtype == "slung_msgs/msg/PayloadDetection" and m.valid:
            quaternion = attitudes.attitude_at(stamp)
            if quaternion is not None:
                c = m.centroid
                detections.append((stamp * 1e-9, c.x, c.y, c.z))
                rotations.append(rotation_matrix(quaternion))
    series = run.series
    pose = _within(np.array(poses).reshape(-1, 4), series)
    detection = np.array(detections).reshape(-1, 4)
    inside = (detection[:, 0] >= series.t[0]) & (detection[:, 0] <= series.t[-1])
    detection, rotation = detection[inside], np.array(rotations).reshape(-1, 3, 3)[inside]
    relative = np.einsum("nij,nj->ni", rotation, detection[:, 1:])
    truth = series.relative_truth(detection[:, 0])
    truth_base = np.einsum("nji,nj->ni", rotation, truth)  # Rᵀ d
    ring = np.array([ring_coordinate(b, mount) for b in truth_base]).reshape(-1, 2)
    return {
        "pose": pose[:, 1:] - series.truth_state(pose[:, 0])[:, :3],
        "payload": relative[:, :2] - truth[:, :2],
        "ring": ring[:, 0],
        "spacing": ring[:, 1],
        "axis": rotation[:, :2, 0],
        "base_x": detection[:, 1] - truth_base[:, 0],
    }


def accel_errors(run: RecordedRun) -> np.ndarray:
    """Return the accelerometer's errors as the filter sees them (n, 3) [m/s²].

    At each IMU sample stamped at a truth sample: the drone's acceleration in map of the sample
    (``acceleration_in_map``) less the model's at the true state under the input held over the
    period ending there (``SlungEstimator._acceleration_update``), the input made from the motor
    command and the attitude as the filter makes it (``thrust_in_map``). On a run the model
    describes (nominal parameters, no wind) that is the sensor's noise, the attitude's in the
    rotation and in the thrust's direction included.
    """
    imu, motors = [], []
    for msgtype, m in run.messages:
        if msgtype == "sensor_msgs/msg/Imu":
            q, f = m.orientation, m.linear_acceleration
            imu.append((from_time_msg(m.header.stamp), [q.w, q.x, q.y, q.z], (f.x, f.y, f.z)))
        elif msgtype == "slung_msgs/msg/MotorCommand":
            motors.append((from_time_msg(m.header.stamp), m.throttle))
    imu.sort(key=lambda s: s[0])
    inputs = _filter_inputs(run.ekf["kf"], imu, motors)
    input_times = [stamp for stamp, _ in inputs]
    params = SlungParams.from_mapping(run.ekf)
    model, series = SlungModel(params), run.series
    errors = []
    for stamp, q, f in imu:
        t = stamp * 1e-9
        k = int(np.searchsorted(series.t, t))
        i = period_ending_at(input_times, stamp)
        a = acceleration_in_map(q, f, params.gravity)
        if i < 0 or k >= len(series.t) or abs(series.t[k] - t) > 1e-6 or a is None:
            continue  # before the first input, or between truth samples
        truth = series.truth_state(np.array([t]))[0]
        errors.append(np.array(a) - model.f(truth, np.array(inputs[i][1]))[5:8])
    return np.array(errors).reshape(-1, 3)


def _filter_inputs(kf: float, imu: list, motors: list) -> list[tuple[int, list[float]]]:
    """Return (stamp, u) of each motor command as the filter makes it.

    The thrust is turned by the latest IMU attitude at or before the command's stamp
    (``EstimatorFrontEnd.attitude_at``).
    """
    imu_times = [sample[0] for sample in imu]
    inputs = []
    for stamp, throttle in sorted(motors, key=lambda c: c[0]):
        i = bisect.bisect_right(imu_times, stamp) - 1
        force = thrust_in_map(kf, throttle, imu[max(i, 0)][1]) if imu else None
        if force is not None:
            inputs.append((stamp, [*force, 0.0, 0.0]))
    return inputs


def ring_samples(runs: list[RecordedRun]) -> dict[str, np.ndarray]:
    """Return every detection's true ring coordinate, spacing [m] and base-x error [m]."""
    per_run = [sensor_errors(run) for run in runs]
    return {k: np.concatenate([e[k] for e in per_run]) for k in ("ring", "spacing", "base_x")}


def ring_table(
    samples: dict[str, np.ndarray], bins: int = RING_BINS, least: int = 3
) -> list[float]:
    """Return the detections' base-x error [ring spacings] per bin of their true ring phase.

    The mean of ``samples`` (``ring_samples``) in each of ``bins`` bins of the phase
    (``ekf.ring_error``); a bin with fewer than ``least`` detections takes the periodic
    interpolation of its neighbours.
    """
    phase = np.mod(samples["ring"], 1.0)
    error = samples["base_x"] / samples["spacing"]
    index = np.minimum((phase * bins).astype(int), bins - 1)
    counts = np.bincount(index, minlength=bins)
    if np.count_nonzero(counts >= least) < 2:
        raise ValueError("too few detections to fit the ring quantization table")
    sums = np.bincount(index, weights=error, minlength=bins)
    centres = (np.arange(bins) + 0.5) / bins
    full = counts >= least
    means = sums[full] / counts[full]
    return [float(v) for v in np.interp(centres, centres[full], means, period=1.0)]


#: the phase noises [ring spacings] and white variances [m²] ``ring_noise`` tries
PHASE_NOISE_GRID = np.linspace(0.0, 0.2, 41)
WHITE_VARIANCE_GRID = np.geomspace(1e-9, 1e-4, 101)
WHITE_COARSE_STEP = 4


def ring_noise(samples: dict[str, np.ndarray]) -> tuple[float, float]:
    """Return the phase noise σ_n [ring spacings] and white variance r [m²] of the detections.

    The base-x error e of a detection at the true ring coordinate φ is modelled as
    Δ g(φ + n) + v, n ~ N(0, σ_n²) (where the sensor sees the payload in the grid about where
    the model puts it, and the table's own error), v ~ N(0, r). (σ_n, r) maximize the
    likelihood ∏ ∫ N(e; Δ g(φ + n), r) N(n; 0, σ_n²) dn (quadrature, grid search) *held out*:
    the samples are split into their first and second half in time, the table fitted on one
    half scores the other, both ways — a table scored on its own data would look exact.
    For each σ_n the likelihood is unimodal in r: r's grid is searched every
    ``WHITE_COARSE_STEP``-th point, then point by point around the best of those.
    """
    half = len(samples["ring"]) // 2
    folds = [{k: v[:half] for k, v in samples.items()}, {k: v[half:] for k, v in samples.items()}]
    nodes, weights = normal_quadrature(4.0, 81)  # coarser than the filter's: a grid search
    models = [RingQuantization(tuple(ring_table(fit))) for fit in folds]
    best = (-np.inf, 0, 0)
    for i, sigma in enumerate(PHASE_NOISE_GRID):
        squares = [
            _half_squares(m, held_out, sigma, nodes) for m, held_out in zip(models, folds[::-1])
        ]
        j, value = _unimodal_argmax(
            lambda j, squares=squares: _white_log_likelihood(
                squares, weights, WHITE_VARIANCE_GRID[j]
            ),
            len(WHITE_VARIANCE_GRID),
            WHITE_COARSE_STEP,
        )
        best = max(best, (value, i, j))
    _, i, j = best
    return float(PHASE_NOISE_GRID[i]), float(WHITE_VARIANCE_GRID[j])


def _half_squares(model: RingQuantization, held_out: dict, sigma: float, nodes) -> np.ndarray:
    """Return ½ (e − Δ g(φ + σ_n n))² of the held-out detections at each quadrature node n."""
    mean = held_out["spacing"][:, None] * model.error(held_out["ring"][:, None] + sigma * nodes)
    return 0.5 * (held_out["base_x"][:, None] - mean) ** 2


def _white_log_likelihood(squares: list[np.ndarray], weights: np.ndarray, r: float) -> float:
    """Return Σ log ∫ N(e; Δ g, r) N(n) dn over the folds' detections, at white variance r."""
    scale = 1.0 / math.sqrt(2.0 * math.pi * r)
    return sum(float(np.sum(np.log(scale * (np.exp(-q / r) @ weights) + 1e-300))) for q in squares)


def _unimodal_argmax(score, count: int, step: int) -> tuple[int, float]:
    """Return (index, value) of the largest ``score(j)``, j < count, of a unimodal score."""
    coarse = {j: score(j) for j in range(0, count, step)}
    centre = max(coarse, key=coarse.get)
    fine = {
        j: coarse.get(j) if j in coarse else score(j)
        for j in range(max(centre - step + 1, 0), min(centre + step, count))
    }
    j = max(fine, key=fine.get)
    return j, fine[j]


def quantization_of(errors: dict[str, np.ndarray], table: list[float]) -> np.ndarray:
    """Return the world x, y error ``table`` predicts for each detection of ``errors`` (m, 2)."""
    g = RingQuantization(tuple(table)).error(errors["ring"])
    return errors["axis"] * (errors["spacing"] * g)[:, None]


def _within(rows: np.ndarray, series: RunSeries) -> np.ndarray:
    """Return the rows (time in column 0) inside the truth's time span."""
    return rows[(rows[:, 0] >= series.t[0]) & (rows[:, 0] <= series.t[-1])]


def measured_noise(
    runs: list[RecordedRun], table: list[float] | None = None, accelerometer: bool = False
) -> dict[str, list[float]]:
    """Return R of the pose and of the detections (and the accelerometer) from their errors.

    With a ring quantization ``table`` the detections' R is measured on what it leaves. With
    ``accelerometer`` also the accelerometer's (``accel_noise``, ``accel_errors``).

    Per axis, the mean square error (a bias included) times (1 + ρ) / (1 − ρ), ρ the errors'
    lag-one correlation (in [0, 0.9]): a filter that trusts its model averages many
    measurements, and N errors of correlation ρ carry the information of N (1 − ρ) / (1 + ρ)
    independent ones (the variance of their mean grows by that factor). Each value is kept
    inside its parameter's range (a perfect simulated sensor gives 0).
    """
    ranges = {spec.name: (spec.low, spec.high) for spec in EKF_PARAMETERS}
    noise = {}
    sensors = [("pose", "pose_noise"), ("payload", "payload_noise")]
    for sensor, name in sensors + ([("accel", "accel_noise")] if accelerometer else []):
        per_run = []
        for run in runs:
            errors = sensor_errors(run) if sensor != "accel" else {"accel": accel_errors(run)}
            e = errors[sensor]
            if sensor == "payload" and table is not None:
                e = e - quantization_of(errors, table)
            per_run.append(e)
        errors = np.vstack(per_run)
        if len(errors) < 2:
            raise ValueError(f"no {sensor} measurements inside the truth's time span")
        low, high = ranges[name]
        square = np.mean(errors**2, axis=0)
        lagged = sum(np.sum(e[1:] * e[:-1], axis=0) for e in per_run if len(e) > 1)
        pairs = sum(max(len(e) - 1, 0) for e in per_run)
        rho = np.clip(lagged / pairs / np.maximum(square, 1e-300), 0.0, 0.9)
        inflated = square * (1.0 + rho) / (1.0 - rho)
        noise[name] = [float(np.clip(v, low, high)) for v in inflated]
    return noise


def estimates_with(run: RecordedRun, input_noise: list[float], noise: dict | None = None):
    """Replay ``run`` through a fresh front end with ``input_noise`` (and R ``noise``)."""
    front = front_end({**run.ekf, **(noise or {}), "input_noise": list(input_noise)})
    estimates = []
    for msgtype, message in run.messages:
        estimates += feed(front, msgtype, message)
    estimates += front.flush()
    length = run.ekf["cable_length"]
    rows = []
    for e in estimates:
        relative, covariance = payload_relative(e, length)
        rows.append((e.stamp_ns * 1e-9, e.x[:10], e.P[:10, :10], relative, covariance, e.cable))
    return estimate_series(rows)


def consistency(
    run: RecordedRun, input_noise: list[float], noise: dict | None = None
) -> dict[str, Any]:
    """NEES share in the 95 % bound, mean NEES, payload − drone RMS error and mean σ (x, y)."""
    est = estimates_with(run, input_noise, noise)
    est = est.within(run.series.t[0], run.series.t[-1])
    nees = nees_values(est, run.series)
    error = est.relative - run.series.relative_truth(est.t)
    sigma = np.sqrt(np.diagonal(est.relative_covariance, axis1=1, axis2=2))
    return {
        "nees_in_95_pct": nees_inside_pct(nees),
        "mean_nees": float(np.mean(nees)),
        "rms_m": {a: float(np.sqrt(np.mean(error[:, i] ** 2))) for i, a in enumerate("xy")},
        "mean_sigma_m": {a: float(np.mean(sigma[:, i])) for i, a in enumerate("xy")},
        "estimates": int(len(est)),
    }


def pooled_share(
    runs: list[RecordedRun], input_noise: list[float], noise: dict | None = None
) -> float:
    """Return the share of NEES inside the bound over every estimate of ``runs`` [%]."""
    inside = total = 0
    for run in runs:
        c = consistency(run, input_noise, noise)
        inside += c["nees_in_95_pct"] * c["estimates"] / 100.0
        total += c["estimates"]
    return 100.0 * inside / max(total, 1)


def fit_scale(
    runs: list[RecordedRun],
    base: list[float],
    target: float = TARGET_PCT,
    bounds: tuple[float, float] = (1e-8, 10.0),
    steps: int = 16,
    noise: dict | None = None,
) -> tuple[float, list[tuple[float, float]]]:
    """Bisect log s in ``bounds`` for the share ``target``; returns s and the (s, share) tried.

    A share above the target even at the lower bound means the measurement noise R alone keeps
    the NEES inside (W may be as small as the bound): the fit then returns the lower bound.
    """
    low, high = (math.log(b) for b in bounds)
    tried = []
    for _ in range(steps):
        middle = 0.5 * (low + high)
        share = pooled_share(runs, [math.exp(middle) * w for w in base], noise)
        tried.append((math.exp(middle), share))
        if share < target:
            low = middle
        else:
            high = middle
    return math.exp(0.5 * (low + high)), tried


def write_noise_yaml(
    path: pathlib.Path, input_noise: list[float], params: dict, comment: str
) -> None:
    """Write a ``--params-file`` for the ekf node (any namespace: ``/**/ekf``)."""
    header = "".join(f"# {line}\n" for line in comment.splitlines())
    params = {**params, "input_noise": [float(w) for w in input_noise]}
    path.write_text(
        header + yaml.safe_dump({"/**/ekf": {"ros__parameters": params}}, sort_keys=False)
    )


def tune_ekf(
    train: list[pathlib.Path],
    test: list[pathlib.Path],
    out: pathlib.Path,
    steps: int = 16,
    overrides: dict | None = None,
    ring: bool = False,
    accelerometer: bool = False,
) -> dict[str, Any]:
    """Fit R and W on ``train``, report on ``test`` (or on ``train``), write the parameters file.

    ``overrides`` (ekf parameters) set the filter being fitted, e.g. the augmented model; they
    go into the parameters file with the fitted noise. With ``ring`` the VLP-16's ring
    quantization table is fitted first (``ring_table``) and R measured on what it leaves; with
    ``accelerometer`` the accelerometer's R is measured and the filter fitted uses it.
    """
    overrides = dict(overrides or {})
    runs = [load_run(b, overrides) for b in train]
    base = list(runs[0].ekf["input_noise"])
    base_noise = {k: list(runs[0].ekf[k]) for k in ("pose_noise", "payload_noise")}
    samples = ring_samples(runs) if ring else None
    table = ring_table(samples) if ring else None
    noise = measured_noise(runs, table, accelerometer)
    if table is not None:
        phase_noise, variance = ring_noise(samples)
        noise["ring_error"], noise["ring_phase_noise"] = table, phase_noise
        noise["payload_noise"][0] = variance  # x: the white part the phase noise leaves
    scale, tried = fit_scale(runs, base, steps=steps, noise=noise)
    fitted = [scale * w for w in base]
    held = [load_run(b, overrides) for b in test] if test else runs
    report = {
        "train": [r.name for r in runs],
        "overrides": overrides,
        "test": [r.name for r in held],
        "held_out": bool(test),
        "base_input_noise": base,
        "base_measurement_noise": base_noise,
        "measurement_noise": noise,
        "scale": scale,
        "input_noise": fitted,
        "bisection": [{"scale": s, "nees_in_95_pct": p} for s, p in tried],
        "runs": [
            {
                "bag": r.name,
                "base": consistency(r, base, base_noise),
                "fitted": consistency(r, fitted, noise),
            }
            for r in held
        ],
    }
    write_noise_yaml(
        out,
        fitted,
        {**overrides, **noise},
        f"slung tune-ekf: R = the sensors' mean square error, W = {scale:.4g} x {base} (NEES "
        f"share {TARGET_PCT:g} % over {len(runs)} training bag(s))",
    )
    return report
