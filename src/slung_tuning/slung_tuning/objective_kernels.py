"""The objective's per-sample accounting compiled with numba for a swarm, ROS-free.

``objective.sample_update`` (eq. 6.46's terms of one sample) is written once on floats; one
vehicle runs it as it is, the swarm's compiled loop (``batch_loop``) runs its nopython twin on
each column (``observe_column``), with the payload's position and swing angle and the drone's
Euler angles taken from the plant's state in the same call (``dynamics.cable_height``,
``cable_swing``, ``rotations.euler_from_quaternion``; a slack column's from its free state).
"""

from __future__ import annotations

import math
import sys

import numba

from slung_sim.core import cable, dynamics_kernels, plant_kernels
from slung_sim.core.dynamics_kernels import compile_functions, kernel_options

from . import objective

_KERNEL = kernel_options(sys.modules[__name__])  # its sources: every module it reaches
_sample_update = compile_functions(objective, ("axis_outside", "sample_update"), options=_KERNEL)[
    "sample_update"
]
_euler_from_quaternion = dynamics_kernels.ROTATIONS["euler_from_quaternion"]


@numba.njit(**_KERNEL, inline="always")
def observe_column(t, state, free, slack, length, targets, accumulators, c):
    """``sample_update`` of column ``c`` at time ``t``: the batch's state (17, N), free (19, N).

    A slack column's payload and swing come from its free state. ``accumulators``: the last
    time outside (3, N), outside now (3, N), the attitude sums (3, N) and the peak swing (N,),
    updated in place.
    """
    last_outside, outside_now, sse, peak = accumulators
    if not slack[c]:  # a taut cable: the payload's views follow from the state
        dx, dy = state[3, c] - state[0, c], state[4, c] - state[1, c]
        height = dynamics_kernels.cable_height(dx, dy, length, math.sqrt)
        position = (state[3, c], state[4, c], state[2, c] - height)
        swing = dynamics_kernels.cable_swing(dx, dy, height, math.sqrt, math.atan2)
    else:
        position = (free[3, c], free[4, c], free[cable.ZP, c])
        swing = plant_kernels.free_swing(free[:, c])
    angles = _euler_from_quaternion(state[10, c], state[11, c], state[12, c], state[13, c])
    last, outside, total, peak[c] = _sample_update(
        t,
        position,
        angles,
        swing,
        targets,
        (last_outside[0, c], last_outside[1, c], last_outside[2, c]),
        (sse[0, c], sse[1, c], sse[2, c]),
        peak[c],
    )
    for k in range(3):
        last_outside[k, c], outside_now[k, c], sse[k, c] = last[k], outside[k], total[k]
