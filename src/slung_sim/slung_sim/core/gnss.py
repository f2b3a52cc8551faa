"""A simulated RTK GNSS receiver on the drone, ROS-free: fixes of the antenna's position in map.

Each fix is the true position plus three errors, per map axis (east, north, up):

- white noise of the fix state's σ (``slung_model.receivers``: RTK fixed about 1 cm horizontal
  and twice that vertical, as u-blox ZED-F9P-class receivers state; float decimetres; single
  metres);
- multipath, a first-order Gauss-Markov process of time constant τ and stationary σ_m,
  discretized exactly at the fix rate: m[k+1] = a m[k] + σ_m √(1 − a²) n[k], a = exp(−Δt/τ);
- in RTK float, a bias drawn when the state is entered and held over the episode (the float
  ambiguities' offset), gone when the fix returns.

A fix is valid at its stamp and released ``latency`` later, as a receiver's solution leaves it
after the epoch. The receiver reports the covariance it believes: white + multipath + bias
variances, the honest one. Fix states follow a schedule of episodes (``parse_episodes``); outside
them the receiver holds the configured state; in ``none`` (an outage) nothing is released.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import math

import numpy as np

from slung_model.receivers import ACCURACY, FIX_STATES, MULTIPATH_SIGMA, MULTIPATH_TIME


@dataclass(frozen=True)
class FixEpisode:
    """The receiver in ``state`` from ``start`` to ``end`` [s of sim time]."""

    state: str
    start: float
    end: float


def parse_episodes(texts) -> tuple[FixEpisode, ...]:
    """Return the episodes of ``["float 20 30", "none 40 45", ...]`` (state, start s, end s).

    ``ValueError`` naming the entry that is no such episode: an unknown state, a start not
    before its end, or episodes that overlap.
    """
    episodes = []
    for text in texts:
        parts = str(text).split()
        try:
            state, start, end = parts[0], float(parts[1]), float(parts[2])
        except (IndexError, ValueError) as exc:
            raise ValueError(
                f"GNSS episode '{text}' must read 'STATE START END' (s), e.g. 'float 20 30'"
            ) from exc
        if len(parts) != 3 or state not in FIX_STATES:
            raise ValueError(
                f"GNSS episode '{text}': the state must be one of {', '.join(FIX_STATES)}, "
                "followed by its start and end [s]"
            )
        if not (0.0 <= start < end and math.isfinite(end)):
            raise ValueError(f"GNSS episode '{text}': needs 0 <= start < end")
        episodes.append(FixEpisode(state, start, end))
    episodes.sort(key=lambda e: e.start)
    for before, after in zip(episodes, episodes[1:]):
        if after.start < before.end:
            raise ValueError(
                f"GNSS episodes '{before.state} {before.start:g} {before.end:g}' and "
                f"'{after.state} {after.start:g} {after.end:g}' overlap"
            )
    return tuple(episodes)


@dataclass(frozen=True)
class GnssConfig:
    """The receiver: rate, latency, multipath and its schedule of fix states."""

    rate: float = 10.0  # Hz
    latency: float = 0.05  # s from the epoch to the solution's release
    multipath_horizontal: float = MULTIPATH_SIGMA[0]  # σ_m [m]
    multipath_vertical: float = MULTIPATH_SIGMA[1]  # σ_m [m]
    multipath_time: float = MULTIPATH_TIME  # τ [s]
    state: str = "fixed"  # outside the episodes
    episodes: tuple[FixEpisode, ...] = field(default_factory=tuple)

    def validate(self) -> None:
        """``ValueError`` naming the parameter out of its domain."""
        if not self.rate > 0.0:
            raise ValueError(f"parameter 'gnss_rate' must be > 0, got {self.rate!r}")
        if not self.latency >= 0.0:
            raise ValueError(f"parameter 'gnss_latency' must be >= 0, got {self.latency!r}")
        if not (self.multipath_horizontal >= 0.0 and self.multipath_vertical >= 0.0):
            raise ValueError("parameters 'gnss_multipath_*' must be >= 0")
        if not self.multipath_time > 0.0:
            raise ValueError("parameter 'gnss_multipath_time' must be > 0")
        if self.state not in FIX_STATES:
            raise ValueError(
                f"parameter 'gnss_state' must be one of {', '.join(FIX_STATES)}, "
                f"got {self.state!r}"
            )

    def state_at(self, t: float) -> str:
        """Return the fix state at sim time ``t`` [s]."""
        for episode in self.episodes:
            if episode.start <= t < episode.end:
                return episode.state
        return self.state


@dataclass(frozen=True)
class GnssFix:
    """One fix: stamp [ns] of its epoch, position in map [m], state, and the σ it reports [m]."""

    stamp_ns: int
    position: np.ndarray
    state: str
    sigma: np.ndarray  # (east, north, up)

    @property
    def covariance(self) -> np.ndarray:
        """The diagonal covariance the receiver reports [m²] (ENU)."""
        return np.diag(self.sigma**2)


class GnssReceiver:
    """Fixes at ``rate`` of a position, with the errors of the module's model, seeded."""

    def __init__(self, config: GnssConfig, rng: np.random.Generator | None = None):
        config.validate()
        self.config = config
        self.period_ns = int(round(1e9 / config.rate))
        self.latency_ns = int(round(config.latency * 1e9))
        self.rng = rng or np.random.default_rng(2)
        self._multipath_sigma = np.array(
            [config.multipath_horizontal, config.multipath_horizontal, config.multipath_vertical]
        )
        self._decay = math.exp(-1.0 / (config.rate * config.multipath_time))
        self._multipath = self._multipath_sigma * self.rng.standard_normal(3)  # stationary start
        self._bias = np.zeros(3)
        self._state: str | None = None
        self._pending: deque[GnssFix] = deque()

    def observe(self, time_ns: int, position: np.ndarray) -> None:
        """Take a fix of ``position`` if ``time_ns`` is an epoch; released ``latency`` later."""
        if time_ns % self.period_ns:
            return
        state = self.config.state_at(time_ns * 1e-9)
        accuracy = ACCURACY.get(state)
        white = self.rng.standard_normal(3)
        drift = self.rng.standard_normal(3)
        entering = self.rng.standard_normal(3)  # drawn every epoch: the streams stay aligned
        self._multipath = (
            self._decay * self._multipath
            + self._multipath_sigma * math.sqrt(1.0 - self._decay**2) * drift
        )
        if state != self._state:
            self._state = state
            bias_sigma = _axes(accuracy.bias_horizontal, accuracy.bias_vertical) if accuracy else 0
            self._bias = bias_sigma * entering
        if accuracy is None:  # an outage: no solution
            return
        white_sigma = _axes(accuracy.horizontal, accuracy.vertical)
        bias_sigma = _axes(accuracy.bias_horizontal, accuracy.bias_vertical)
        error = white_sigma * white + self._multipath + self._bias
        sigma = np.sqrt(white_sigma**2 + self._multipath_sigma**2 + bias_sigma**2)
        position = np.asarray(position, dtype=float)
        if position.ndim == 2:  # a batch (3, N): one error for every vehicle
            error = error[:, None]
        fix = GnssFix(time_ns, position + error, state, sigma)
        self._pending.append(fix)

    def release(self, time_ns: int) -> list[GnssFix]:
        """Return the fixes whose latency has elapsed by ``time_ns``, oldest first."""
        out = []
        while self._pending and self._pending[0].stamp_ns + self.latency_ns <= time_ns:
            out.append(self._pending.popleft())
        return out


def _axes(horizontal: float, vertical: float) -> np.ndarray:
    return np.array([horizontal, horizontal, vertical])
