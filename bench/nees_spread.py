#!/usr/bin/env python3
"""Benchmark (not a test): how far one short run's NEES share strays for a *consistent* filter.

The robustness envelope judges each 10 s run by the share of its NEES inside the χ²(10) 95 %
bound, with a goal of 93-97 %. That share is a mean of strongly correlated samples (the estimates
come at 100 Hz, the filter's error moves over seconds), so one run's share has a spread of its own,
whatever the filter. This measures that floor two ways, in this run:

1. Monte Carlo of an exactly consistent filter: a linear Kalman filter on the very model that
   makes the data (five axes of position and velocity driven by white acceleration, three seen
   at 100 Hz with 1 mm noise — the drone's pose — and two at 10 Hz with 5 mm — the payload's
   detection; ten states, as the EKF's NEES), started from a draw of its own P0. Its NEES is
   χ²(10) at every step by construction, so any spread of the share is sampling alone.
2. The recorded runs (``bags/robustness*``, when present): the effective number of independent
   samples of the inside/outside indicator, N (1 − ρ̄) / (1 + ρ̄)-style from its
   autocorrelation (Geyer's initial positive sequence), and the share's standard error from it.

Run: ``source tools/env.sh && python bench/nees_spread.py [runs] [bags...]``.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
from scipy.stats import chi2

DT, DURATION = 0.01, 10.0
BOUND = float(chi2.ppf(0.95, 10))


def axis_filter(q: float, r: float, every: int, steps: int):
    """P⁺ of one axis at every step (it does not depend on the data), F, Q, the update steps."""
    F = np.array([[1.0, DT], [0.0, 1.0]])
    Q = q * np.array([[DT**3 / 3, DT**2 / 2], [DT**2 / 2, DT]])
    H = np.array([[1.0, 0.0]])
    P = np.diag([r, q]) * 10.0
    gains, covariances = [], []
    for k in range(steps):
        P = F @ P @ F.T + Q
        K = np.zeros((2, 1))
        if k % every == 0:
            S = H @ P @ H.T + r
            K = P @ H.T / S
            P = (np.eye(2) - K @ H) @ P
        gains.append(K)
        covariances.append(P.copy())
    return F, Q, H, gains, covariances


def consistent_shares(runs: int, q: float, seed: int = 0) -> np.ndarray:
    """Share of NEES inside the bound per 10 s run of the exactly consistent filter."""
    rng = np.random.default_rng(seed)
    steps = int(DURATION / DT)
    axes = [(q, 1e-6, 1)] * 3 + [(q, 2.5e-5, 10)] * 2  # (q, R, update every k steps)
    nees = np.zeros((steps, runs))
    for q_axis, r, every in axes:
        F, Q, H, gains, covariances = axis_filter(q_axis, r, every, steps)
        chol_q = np.linalg.cholesky(Q)
        error = np.linalg.cholesky(covariances[0]) @ rng.standard_normal((2, runs))
        # the estimation error of a KF evolves as e⁺ = (I − K H)(F e + w) − K v on its own model
        for k in range(steps):
            w = chol_q @ rng.standard_normal((2, runs))
            prior = F @ error + w if k else error
            if gains[k].any():
                v = np.sqrt(r) * rng.standard_normal((1, runs))
                prior = prior - gains[k] @ (H @ prior + v)
            error = prior
            nees[k] += np.einsum("ir,ij,jr->r", error, np.linalg.inv(covariances[k]), error)
    return (nees <= BOUND).mean(axis=0) * 100.0


def effective_samples(indicator: np.ndarray) -> float:
    """N / (1 + 2 Σ ρ_k) of a 0/1 series, the sum over Geyer's initial positive pairs."""
    x = indicator - indicator.mean()
    n = len(x)
    if not x.any():
        return float(n)
    acf = np.correlate(x, x, "full")[n - 1 :] / (x @ x)
    total = 0.0
    for k in range(1, n - 1, 2):
        pair = acf[k] + acf[k + 1]
        if pair <= 0.0:
            break
        total += pair
    return n / (1.0 + 2.0 * total)


def recorded(bags: list[pathlib.Path]) -> None:
    """Print each bag's share, effective sample count and the share's standard error."""
    from slung_analysis.core.summary import nees_values
    from slung_experiments.tune_ekf import estimates_with, load_run

    print("| run | estimates | share inside | effective samples | standard error |")
    print("|---|---|---|---|---|")
    for bag in bags:
        run = load_run(bag)
        est = estimates_with(run, run.ekf["input_noise"]).within(run.series.t[0], run.series.t[-1])
        inside = (nees_values(est, run.series) <= BOUND).astype(float)
        p, n_eff = inside.mean(), effective_samples(inside)
        se = np.sqrt(max(p * (1 - p), 1e-12) / n_eff) * 100
        print(
            f"| {bag.parent.parent.name}/{bag.parent.name} | {len(inside)} | {p * 100:.1f} % | "
            f"{n_eff:.0f} | {se:.1f} points |"
        )


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    print(f"Exactly consistent linear KF, {runs} runs of {DURATION:g} s each, χ²(10) 95 % bound")
    print(
        "| white-acceleration density q [m²/s³] | mean share | 5-95 % of runs | runs in 93-97 % |"
    )
    print("|---|---|---|---|")
    for q in (1e-3, 1e-2, 1e-1):
        shares = consistent_shares(runs, q)
        low, high = np.percentile(shares, [5, 95])
        inside = np.mean((shares >= 93.0) & (shares <= 97.0)) * 100
        print(f"| {q:g} | {shares.mean():.1f} % | {low:.1f}-{high:.1f} % | {inside:.0f} % |")
    bags = [pathlib.Path(b) for b in sys.argv[2:]]
    if bags:
        print()
        recorded(bags)


if __name__ == "__main__":
    main()
