"""Buried pipes found in a radargram, placed by each trace's own georeference. ROS-free.

ImpDAR's migrations assume a flat datum and one velocity; a drone's antenna flies at a varying
height over varying ground, so here the pipe is fitted to its reflection's arrival times with
each trace's own antenna position and height:

1. *time zero*: the wavelet's delay t₀ is the direct wave's envelope peak less its path o/c
   (o the antenna offset), and the ground's echo is expected at t₀ + 2·√(h² + (o/2)²)/c (h
   the trace's height above the sensed ground);
2. *picks*: with the background removed (``remove_background``: the direct wave and the
   ground's echo go), the
   strongest reflection below the ground is the pipe's apex (its envelope's peak); the apex's
   wavelet is followed trace by trace outwards by cross-correlation while the envelope stays
   above a quarter of the apex's;
3. *fit*: t = t₀ + T(tx → axis) + T(axis → rx) − 2 r n / c, with T the least time (Fermat;
   Snell's law at the ground) through air, then soil of index n = √εr, across the sensed
   ground's profile under the line's traces, and (s, z) the pipe's axis along the line and
   its height, r its radius; a robust least squares (soft-L1), each pick weighted by its
   strength against the apex's (its timing error grows as its echo weakens), σ from the
   Jacobian.

The reflection comes from the pipe's crown, so its depth (axis depth − r) is what the times
fix: the axis depth and the radius trade against each other along the hyperbola's curvature
and come with larger σ (docs/radar.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.constants import c as C0  # m/s
from scipy.optimize import least_squares
from scipy.signal import hilbert

REFRACTION_POINTS = 121  # candidate ground crossings of a ray
FOLLOW_WINDOW = 0.6e-9  # a pick follows its neighbour's within this [s]
FOLLOW_FLOOR = 0.25  # of the apex's envelope: below it the reflection is lost
BELOW_GROUND = 2.0  # picks start this many wavelet lengths after the ground's echo
MIN_PICKS = 9
WEAKEST = 0.15  # of the strongest candidate's envelope: weaker ones are not pipes
ATTEMPTS = 5  # candidates tried a pipe
MAX_RESIDUAL = 0.15e-9  # a pipe's fit misses its picks by at most this (RMS) [s]
MIN_CROWN = 0.05  # a pipe's crown lies at least this far under the ground [m]
SAME_PIPE = 0.3  # fits closer than this along the line are one pipe [m]
WAVELET_SPAN = 1.5e-9  # the apex's wavelet matched on the flanks reaches this either side [s]


@dataclass(frozen=True)
class LineTraces:
    """A line's radargram and where each trace was by one georeference."""

    data: np.ndarray  # (samples, traces)
    dt: float  # s
    along: np.ndarray  # (traces,) the antenna's distance along the line [m]
    antenna: np.ndarray  # (traces,) the antenna's height in map [m]
    ground: np.ndarray  # (traces,) the sensed ground's height under it in map [m]
    offset: float  # antenna separation [m]

    def subset(self, index: np.ndarray) -> LineTraces:
        """Return the traces ``index`` only."""
        return LineTraces(
            self.data[:, index],
            self.dt,
            self.along[index],
            self.antenna[index],
            self.ground[index],
            self.offset,
        )


@dataclass(frozen=True)
class PipeFit:
    """A pipe located on one line."""

    along: float  # of its axis along the line [m]
    axis: float  # its axis' height in map [m]
    radius: float  # m
    depth: float  # of its axis below the sensed ground above it [m]
    crown: float  # of its top (axis depth − radius): what the reflection times fix best [m]
    sigma: tuple[float, float, float]  # of along, axis, radius [m]
    picks: np.ndarray  # (k, 3) trace index, arrival time [s], strength against the apex's
    residual_rms: float  # s


def refracted_time(
    s_a: np.ndarray,
    z_a: np.ndarray,
    s_p: float,
    z_p: float,
    profile: tuple[np.ndarray, np.ndarray],
    n: float,
) -> np.ndarray:
    """Return the least travel time from antennas (s_a, z_a) in air to (s_p, z_p) in soil [s].

    Across the ground ``profile`` (distances along the line, ground heights; the sensed
    ground under the traces): Fermat's least time over the point u where the ray crosses the
    ground, on a grid of ``REFRACTION_POINTS`` between antenna and target refined by a
    parabola through the least three (Snell's law where the ground is flat).
    """
    s_a, z_a = np.atleast_1d(s_a), np.atleast_1d(z_a)
    frac = np.linspace(0.0, 1.0, REFRACTION_POINTS)
    u = s_a[:, None] + (s_p - s_a)[:, None] * frac[None, :]
    g = np.interp(u, profile[0], profile[1])
    above, below = np.maximum(z_a[:, None] - g, 1e-6), np.maximum(g - z_p, 1e-6)
    time = np.hypot(u - s_a[:, None], above) + n * np.hypot(s_p - u, below)
    k = np.clip(np.argmin(time, axis=1), 1, REFRACTION_POINTS - 2)
    rows = np.arange(len(s_a))
    a, b, c = time[rows, k - 1], time[rows, k], time[rows, k + 1]
    bend = a - 2.0 * b + c
    shift = np.where(bend > 0.0, 0.5 * (a - c) / np.where(bend > 0.0, bend, 1.0), 0.0)
    least = b - 0.25 * (a - c) * shift
    return np.minimum(least, time.min(axis=1)) / C0


def reflection_time(traces: LineTraces, n: float, t0: float, params) -> np.ndarray:
    """Return each trace's arrival of a pipe's reflection (module docstring, step 3)."""
    s, z, r = params
    half = 0.5 * traces.offset
    order = np.argsort(traces.along)
    profile = (traces.along[order], traces.ground[order])
    go = refracted_time(traces.along - half, traces.antenna, s, z, profile, n)
    back = refracted_time(traces.along + half, traces.antenna, s, z, profile, n)
    return t0 + go + back - 2.0 * r * n / C0


def envelope(data: np.ndarray) -> np.ndarray:
    """Return the traces' envelopes (the analytic signal's magnitude along time)."""
    return np.abs(hilbert(data, axis=0))


def _peak_time(env: np.ndarray, i: int, lo: int, hi: int, dt: float) -> tuple[float, float]:
    """Return the envelope's peak of trace ``i`` in samples [lo, hi): its time and height.

    The time is refined by a parabola through the peak's three samples.
    """
    lo, hi = max(lo, 1), min(hi, env.shape[0] - 1)
    k = lo + int(np.argmax(env[lo:hi, i]))
    a, b, c = env[k - 1, i], env[k, i], env[k + 1, i]
    bend = a - 2 * b + c
    shift = 0.5 * (a - c) / bend if bend < 0 else 0.0
    return (k + shift) * dt, float(b)


def time_zero(traces: LineTraces) -> tuple[float, np.ndarray, float]:
    """Return the wavelet's delay t₀, each trace's expected ground echo, the wavelet's length.

    Step 1 of the module docstring.
    t₀ is the direct wave's envelope peak (the strongest, the same on every trace) less its
    path o/c: GPR's usual time-zero. The length is the time the direct wave's envelope stays
    above half its peak after it.
    """
    env = envelope(traces.data.mean(axis=1, keepdims=True))[:, 0]
    k = int(np.argmax(env))
    direct, _ = _peak_time(env[:, None], 0, k - 2, k + 3, traces.dt)
    t0 = direct - traces.offset / C0
    air = 2.0 * np.hypot(traces.antenna - traces.ground, 0.5 * traces.offset) / C0
    after = np.nonzero(env[k:] < 0.5 * env[k])[0]
    length = (after[0] if len(after) else 1) * traces.dt
    return t0, t0 + air, float(length)


def remove_background(data: np.ndarray, ground_time: np.ndarray, dt: float) -> np.ndarray:
    """Return the traces without what every trace shares: the direct wave, the ground's echo.

    The direct wave arrives at one time on every trace: the line's mean trace goes. The
    ground's echo moves with the antenna's height: each trace is shifted to put its expected
    echo at the line's median time, the mean of the shifted traces goes, and each is shifted
    back. A pipe's echo, at a time of its own on each trace, stays.
    """
    clean = data - data.mean(axis=1, keepdims=True)
    t = np.arange(clean.shape[0]) * dt
    shift = ground_time - np.median(ground_time)
    aligned = np.column_stack(
        [np.interp(t + shift[i], t, clean[:, i]) for i in range(clean.shape[1])]
    )
    aligned -= aligned.mean(axis=1, keepdims=True)
    return np.column_stack(
        [np.interp(t - shift[i], t, aligned[:, i]) for i in range(clean.shape[1])]
    )


def pick_pipes(
    traces: LineTraces, ground_time: np.ndarray, count: int, below: float = 1.5e-9
) -> list[np.ndarray]:
    """Return up to ``count`` pipes' picks (step 2).

    Each (k, 3): trace index, arrival [s], envelope against the apex's (the pick's weight).
    Candidates come strongest first; one that cannot be followed over ``MIN_PICKS`` traces
    (what the ground's echo leaves where the antenna's height varied) is blanked and the next
    tried, down to ``WEAKEST`` of the strongest and at most ``ATTEMPTS`` a pipe.
    """
    clean = remove_background(traces.data, ground_time, traces.dt)
    env = envelope(clean)
    t = np.arange(env.shape[0]) * traces.dt
    mask = t[:, None] > (ground_time[None, :] + below)
    env = np.where(mask, env, 0.0)
    found = []
    strongest = float(env.max())
    for _ in range(ATTEMPTS * count):
        k, i = np.unravel_index(int(np.argmax(env)), env.shape)
        apex = env[k, i]
        if apex < WEAKEST * strongest or apex <= 0.0:
            break
        picks = _follow(clean, env, i, k, apex, traces.dt)
        if len(picks) >= MIN_PICKS:
            found.append(picks)
            if len(found) == count:
                break
        _erase(env, picks, traces.dt)
    return found


def _follow(
    clean: np.ndarray, env: np.ndarray, i0: int, k0: int, apex: float, dt: float
) -> np.ndarray:
    """Follow a reflection from its apex (trace i0, sample k0) both ways.

    The apex's time is its envelope peak; every other trace's is the apex's plus the lag that
    best matches the apex's wavelet (cross-correlation, refined by a parabola), searched
    within ``FOLLOW_WINDOW`` of its neighbour's, so that one feature of the wavelet is
    followed whatever its envelope does along the flanks.
    """
    window = max(2, int(FOLLOW_WINDOW / dt))
    half = max(2, int(WAVELET_SPAN / dt))
    t_apex = _peak_time(env, i0, k0 - window, k0 + window + 1, dt)[0]
    lo, hi = max(k0 - half, 0), min(k0 + half + 1, clean.shape[0])
    template = clean[lo:hi, i0]
    picks = {i0: (t_apex, 1.0)}
    for step in (-1, 1):
        lag, i = 0, i0 + step
        while 0 <= i < clean.shape[1]:
            strength = env[k0 + lag, i] / apex
            if strength < FOLLOW_FLOOR:
                break
            shift = _best_lag(clean[:, i], template, lo + lag, window)
            lag = int(round(shift)) + lag
            picks[i] = (t_apex + (lag + shift - round(shift)) * dt, strength)
            i += step
    return np.array([(i, *picks[i]) for i in sorted(picks)], dtype=float)


def _best_lag(trace: np.ndarray, template: np.ndarray, start: int, window: int) -> float:
    """Return the lag (samples, from ``start``) within ±window where ``template`` fits best."""
    n = len(template)
    lags = np.arange(-window, window + 1)
    lags = lags[(start + lags >= 0) & (start + lags + n <= len(trace))]
    score = np.array([np.dot(trace[start + k : start + k + n], template) for k in lags])
    j = int(np.argmax(score))
    if 0 < j < len(score) - 1:
        a, b, c = score[j - 1], score[j], score[j + 1]
        bend = a - 2 * b + c
        if bend < 0:
            return float(lags[j] + 0.5 * (a - c) / bend)
    return float(lags[j])


def _erase(env: np.ndarray, picks: np.ndarray, dt: float) -> None:
    """Blank a followed reflection (and its ringing) so that the next strongest is another."""
    span = int(6e-9 / dt)
    for i, time, _ in picks:
        k = int(round(time / dt))
        env[max(k - span, 0) : k + 3 * span, int(i)] = 0.0


def fit_pipe(traces: LineTraces, picks: np.ndarray, n: float, t0: float) -> PipeFit:
    """Fit a pipe's axis and radius to its picks (step 3)."""
    sub = traces.subset(picks[:, 0].astype(int))
    apex = int(np.argmin(picks[:, 1]))
    ground = float(sub.ground[apex])
    depth0 = (picks[apex, 1] - t0) * C0 / (2.0 * n) - (sub.antenna[apex] - ground) / n
    start = np.array([sub.along[apex], ground - max(depth0, 0.05) - 0.05, 0.05])
    bounds = ([sub.along.min(), ground - 10.0, 0.0], [sub.along.max(), ground - 0.01, 1.0])
    result = least_squares(
        lambda p: (reflection_time(sub, n, t0, p) - picks[:, 1]) * picks[:, 2] * 1e9,
        np.clip(start, bounds[0], bounds[1]),
        bounds=bounds,
        loss="soft_l1",
        f_scale=0.1,
        x_scale=[0.1, 0.1, 0.05],
    )
    residual = result.fun / 1e9
    dof = max(len(residual) - 3, 1)
    jac = result.jac
    try:
        cov = np.linalg.inv(jac.T @ jac) * float(np.sum(result.fun**2) / dof)
        sigma = tuple(float(v) for v in np.sqrt(np.clip(np.diag(cov), 0.0, None)))
    except np.linalg.LinAlgError:
        sigma = (np.nan, np.nan, np.nan)
    s, z, r = result.x
    ground_above = float(np.interp(s, sub.along, sub.ground))
    return PipeFit(
        along=float(s),
        axis=float(z),
        radius=float(r),
        depth=ground_above - float(z),
        crown=ground_above - float(z) - float(r),
        sigma=sigma,
        picks=picks,
        residual_rms=float(np.sqrt(np.mean(residual**2))),
    )


def locate_pipes(traces: LineTraces, permittivity: float, count: int = 4) -> list[PipeFit]:
    """Return the pipes found on one line, in the order of their strength.

    A fit whose times miss its picks by more than ``MAX_RESIDUAL`` or whose crown lies within
    ``MIN_CROWN`` of the ground is no pipe (an echo the background removal left); of fits
    within ``SAME_PIPE`` of each other along the line (one reflection followed in pieces) the
    one that fits best stays.
    """
    n = float(np.sqrt(permittivity))
    t0, ground_time, length = time_zero(traces)
    below = BELOW_GROUND * length
    fits = [fit_pipe(traces, p, n, t0) for p in pick_pipes(traces, ground_time, count, below)]
    fits = [f for f in fits if f.residual_rms <= MAX_RESIDUAL and f.crown >= MIN_CROWN]
    kept: list[PipeFit] = []
    for fit in sorted(fits, key=lambda f: f.residual_rms):
        if all(abs(fit.along - k.along) > SAME_PIPE for k in kept):
            kept.append(fit)
    return sorted(kept, key=fits.index)
