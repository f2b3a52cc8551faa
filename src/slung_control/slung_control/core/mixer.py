"""Motor mixing of thesis eqs. 6.37-6.38: u = M⁻¹ [F, τx, τy, τz], clipped to [0, 1], ROS-free.

The matrix M is the plant's own actuation model (``slung_model.actuation``), so the mixer is
the exact inverse of what the plant applies.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from slung_model.actuation import QDroneActuation, clipped_throttle, rows_times


@dataclass
class MixResult:
    """Throttles u1..u4 in [0, 1] and whether any was clipped."""

    throttle: np.ndarray
    saturated: bool | np.ndarray


def mixed_throttles(inverse, wrench):
    """Return u = M⁻¹ w and u held in [0, 1] for one vehicle's wrench (eqs. 6.37-6.38), on floats.

    ``inverse``: M⁻¹ as nested lists or an array. The mixer's arithmetic for one vehicle, and
    compiled in the tuner's swarm loop (``slung_tuning.batch_loop``).
    """
    raw = rows_times(inverse, wrench)
    return raw, (
        clipped_throttle(raw[0]),
        clipped_throttle(raw[1]),
        clipped_throttle(raw[2]),
        clipped_throttle(raw[3]),
    )


class Mixer:
    """u = M⁻¹ w with saturation; rejects non-finite wrenches."""

    def __init__(self, actuation: QDroneActuation = QDroneActuation()):
        actuation.validate()
        self.actuation = actuation
        #: M⁻¹ (4, 4): wrench → throttles before clipping
        self.inverse = np.linalg.inv(actuation.matrix())
        self._inverse_rows = self.inverse.tolist()

    def mix(self, wrench) -> MixResult:
        """Throttles for [F, τx, τy, τz] (shape (4,) or (4, N)); ``ValueError`` if not finite."""
        if not (isinstance(wrench, np.ndarray) and wrench.ndim == 2):
            return self._mix_one(wrench)
        w = np.asarray(wrench, dtype=float)
        if w.shape[0] != 4 or not np.isfinite(w).all():
            raise ValueError(f"wrench must be 4 finite numbers [F, tx, ty, tz], got {w.tolist()}")
        raw = self.inverse @ w
        throttle = raw.clip(0.0, 1.0)
        return MixResult(throttle, (throttle != raw).any(axis=0))

    def _mix_one(self, wrench) -> MixResult:
        """``mix`` of one vehicle, on Python floats.

        numpy's per-call cost would dominate four numbers; a batch's matrix product sums in
        another order, so the two are equal up to rounding.
        """
        w = wrench.tolist() if isinstance(wrench, np.ndarray) else [float(v) for v in wrench]
        if len(w) != 4 or not all(map(math.isfinite, w)):
            raise ValueError(f"wrench must be 4 finite numbers [F, tx, ty, tz], got {w}")
        raw, throttle = mixed_throttles(self._inverse_rows, w)
        return MixResult(np.array(throttle), throttle != raw)
