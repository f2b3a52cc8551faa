"""``slung tune-ekf BAG...``: the EKF's input noise W fitted to recorded runs, by NEES consistency.

W (thesis eq. 4.34, ``ekf.input_noise``) is the variance of the unmodelled forces on drone and
payload; with too large a W the covariance P is larger than the error, with too small a W smaller.
A consistent filter has the normalized estimation error squared NEES = eᵀP⁻¹e (e: estimate −
truth, 10 states) inside the χ²(10) 95 % bound for about 95 % of its estimates. The fit keeps
the ratios of the five inputs of the given W and scales them by one factor s: the share inside the
bound grows with s, so a bisection on log s finds the s whose share over the training bags is the
target (95 %). The bags are replayed through the same ``front_end`` as ``slung replay`` and the
``ekf`` node, with every other parameter as recorded; held-out bags (``--test``) report how the
fitted W does on runs it has not seen, beside the W it started from. The result is a parameters
file the ``ekf`` node loads (``--ros-args --params-file``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import pathlib
from typing import Any

import numpy as np
import yaml

from slung_estimation.core.config import front_end
from slung_estimation.core.estimator import payload_relative_covariance

from .core.bagio import read_raw, typestore
from .core.series import RunSeries, estimate_series, load_series
from .core.summary import NEES_BOUND_95, nees_values
from .replay import feed, is_estimator_input, plan_replay

TARGET_PCT = 95.0


@dataclass
class RecordedRun:
    """A bag's estimator inputs (decoded once), its truth and its recorded ekf parameters."""

    name: str
    messages: list[tuple[str, Any]]
    series: RunSeries
    ekf: dict[str, Any]


def load_run(bag: pathlib.Path) -> RecordedRun:
    """Decode the estimator inputs and the truth of ``bag``."""
    store = typestore()
    messages = [
        (msgtype, store.deserialize_cdr(raw, msgtype))
        for topic, msgtype, _, raw in read_raw(bag)
        if is_estimator_input(topic, msgtype)
    ]
    return RecordedRun(str(bag), messages, load_series(bag), plan_replay(bag, {}, {}).ekf)


def estimates_with(run: RecordedRun, input_noise: list[float]):
    """Replay ``run`` through a fresh front end with ``input_noise``; its ``EstimateSeries``."""
    front = front_end({**run.ekf, "input_noise": list(input_noise)})
    estimates = []
    for msgtype, message in run.messages:
        estimates += feed(front, msgtype, message)
    estimates += front.flush()
    length = run.ekf["cable_length"]
    rows = []
    for e in estimates:
        relative, covariance = payload_relative_covariance(e.x, e.P, length)
        rows.append((e.stamp_ns * 1e-9, e.x[:10], e.P[:10, :10], relative, covariance))
    return estimate_series(rows)


def consistency(run: RecordedRun, input_noise: list[float]) -> dict[str, Any]:
    """NEES share in the 95 % bound, mean NEES, payload − drone RMS error and mean σ (x, y)."""
    est = estimates_with(run, input_noise)
    est = est.within(run.series.t[0], run.series.t[-1])
    nees = nees_values(est, run.series)
    error = est.relative - run.series.relative_truth(est.t)
    sigma = np.sqrt(np.diagonal(est.relative_covariance, axis1=1, axis2=2))
    return {
        "nees_in_95_pct": float(100.0 * np.mean(nees <= NEES_BOUND_95)),
        "mean_nees": float(np.mean(nees)),
        "rms_m": {a: float(np.sqrt(np.mean(error[:, i] ** 2))) for i, a in enumerate("xy")},
        "mean_sigma_m": {a: float(np.mean(sigma[:, i])) for i, a in enumerate("xy")},
        "estimates": int(len(est)),
    }


def pooled_share(runs: list[RecordedRun], input_noise: list[float]) -> float:
    """Return the share of NEES inside the bound over every estimate of ``runs`` [%]."""
    inside = total = 0
    for run in runs:
        c = consistency(run, input_noise)
        inside += c["nees_in_95_pct"] * c["estimates"] / 100.0
        total += c["estimates"]
    return 100.0 * inside / max(total, 1)


def fit_scale(
    runs: list[RecordedRun],
    base: list[float],
    target: float = TARGET_PCT,
    bounds: tuple[float, float] = (1e-8, 10.0),
    steps: int = 16,
) -> tuple[float, list[tuple[float, float]]]:
    """Bisect log s in ``bounds`` for the share ``target``; returns s and the (s, share) tried.

    A share above the target even at the lower bound means the measurement noise R alone keeps
    the NEES inside (W may be as small as the bound): the fit then returns the lower bound.
    """
    low, high = (math.log(b) for b in bounds)
    tried = []
    for _ in range(steps):
        middle = 0.5 * (low + high)
        share = pooled_share(runs, [math.exp(middle) * w for w in base])
        tried.append((math.exp(middle), share))
        if share < target:
            low = middle
        else:
            high = middle
    return math.exp(0.5 * (low + high)), tried


def write_noise_yaml(path: pathlib.Path, input_noise: list[float], comment: str) -> None:
    """Write a ``--params-file`` for the ekf node (any namespace: ``/**/ekf``)."""
    header = "".join(f"# {line}\n" for line in comment.splitlines())
    params = {"input_noise": [float(w) for w in input_noise]}
    path.write_text(
        header + yaml.safe_dump({"/**/ekf": {"ros__parameters": params}}, sort_keys=False)
    )


def tune_ekf(
    train: list[pathlib.Path], test: list[pathlib.Path], out: pathlib.Path, steps: int = 16
) -> dict[str, Any]:
    """Fit W on ``train``, report on ``test`` (or on ``train``), write the parameters file."""
    runs = [load_run(b) for b in train]
    base = list(runs[0].ekf["input_noise"])
    scale, tried = fit_scale(runs, base, steps=steps)
    fitted = [scale * w for w in base]
    held = [load_run(b) for b in test] if test else runs
    report = {
        "train": [r.name for r in runs],
        "test": [r.name for r in held],
        "held_out": bool(test),
        "base_input_noise": base,
        "scale": scale,
        "input_noise": fitted,
        "bisection": [{"scale": s, "nees_in_95_pct": p} for s, p in tried],
        "runs": [
            {"bag": r.name, "base": consistency(r, base), "fitted": consistency(r, fitted)}
            for r in held
        ],
    }
    write_noise_yaml(
        out,
        fitted,
        f"slung tune-ekf: W = {scale:.4g} x {base} (NEES share {TARGET_PCT:g} % over "
        f"{len(runs)} training bag(s))",
    )
    return report
