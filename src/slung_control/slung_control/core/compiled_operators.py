"""The operators' section arithmetic compiled with numba for a stacked batch, ROS-free.

``fractional.section_step`` is the one place a second-order section is computed; one controller
runs it on Python floats, the tuner's ``StackedOperator`` runs its compiled twin
(``slung_model.compiled.compile_functions``) over every column of the stacked cascade, which
replaces ~9 numpy calls per section and sample.
"""

from __future__ import annotations

import numba
import numpy as np

from slung_model.compiled import compile_functions

from . import fractional

_section_step = compile_functions(fractional, ("section_step",))["section_step"]


@numba.njit(nogil=True, error_model="numpy")
def _cascade_kernel(coeffs, state, x, y, pending):
    for k in range(coeffs.shape[2]):
        v = x[k]
        for s in range(coeffs.shape[0]):
            v, after = _section_step(
                (
                    coeffs[s, 0, k],
                    coeffs[s, 1, k],
                    coeffs[s, 2, k],
                    coeffs[s, 3, k],
                    coeffs[s, 4, k],
                ),
                (state[s, 0, k], state[s, 1, k]),
                v,
            )
            pending[s, 0, k] = after[0]
            pending[s, 1, k] = after[1]
        y[k] = v


def cascade_columns(
    coeffs: np.ndarray, state: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Run K cascades (S, 5, K) in state (S, 2, K) on inputs ``x``: outputs (K,), new state."""
    y = np.empty(coeffs.shape[2])
    pending = np.empty_like(state)
    _cascade_kernel(coeffs, state, np.ascontiguousarray(x, dtype=float), y, pending)
    return y, pending
