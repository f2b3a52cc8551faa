"""The objective's per-sample accounting compiled with numba for a swarm, ROS-free.

``objective.sample_update`` (eq. 6.46's terms of one sample) is written once on floats; one
vehicle runs it as it is, a batch runs its nopython twin over every column here
(``slung_sim.core.dynamics_kernels.compile_functions``), with the payload's position and
swing angle and the drone's Euler angles taken from the plant's state in the same call
(``dynamics.cable_height``, ``cable_swing``, ``rotations.euler_from_quaternion``) instead of
~40 numpy calls on N-vectors.
"""

from __future__ import annotations

import math
import sys

import numba
import numpy as np

from slung_model import dynamics, rotations
from slung_sim.core import dynamics_kernels
from slung_sim.core.dynamics_kernels import compile_functions, kernel_options

from . import objective

_KERNEL = kernel_options(sys.modules[__name__], objective, dynamics, rotations, dynamics_kernels)
_sample_update = compile_functions(objective, ("axis_outside", "sample_update"), options=_KERNEL)[
    "sample_update"
]
_euler_from_quaternion = dynamics_kernels.ROTATIONS["euler_from_quaternion"]


@numba.njit(**_KERNEL)
def _observe_kernel(t, state, length, views, targets, last_outside, outside_now, sse, peak):
    """``sample_update`` of every column; ``views``: the slack columns' payload and swing."""
    slack, positions, swings = views
    for c in range(state.shape[1]):
        if not slack[c]:  # a taut cable: the payload's views follow from the state
            dx, dy = state[3, c] - state[0, c], state[4, c] - state[1, c]
            height = dynamics_kernels.cable_height(dx, dy, length, math.sqrt)
            position = (state[3, c], state[4, c], state[2, c] - height)
            swing = dynamics_kernels.cable_swing(dx, dy, height, math.sqrt, math.atan2)
        else:
            position = (positions[0, c], positions[1, c], positions[2, c])
            swing = swings[c]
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


def observe_columns(accumulator: objective.StepObjective, plant) -> None:
    """Account for the batch plant's current state in ``accumulator`` (its arrays, in place).

    Columns in free flight (a slack cable) take the plant's own views of the payload.
    """
    views = plant.free_payload_views()
    _observe_kernel(
        plant.time,
        np.ascontiguousarray(plant.state),
        float(plant.config.params.cable_length),
        views,
        accumulator.axis_targets,
        accumulator.last_outside,
        accumulator.outside_now,
        accumulator.attitude_sse,
        accumulator.max_swing,
    )


class BatchStepObjective(objective.StepObjective):
    """``StepObjective`` of a swarm: each step's samples accounted for in one compiled call."""

    def observe(self, loop, command, throttle) -> None:
        """Account for the batch plant's state at this step, every column."""
        p = loop.sim.plant
        if self.last_outside is None:
            self._start(p.batch_shape, p.config.dt)
        observe_columns(self, p)
