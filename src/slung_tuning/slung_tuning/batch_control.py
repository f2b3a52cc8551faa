"""The controllers of a swarm: the flight laws run compiled over a batch's columns, ROS-free.

``slung_control`` writes each law once, on the floats of one vehicle. A swarm of N particles is
one controller whose gains are (N,) arrays: these subclasses keep the flight classes' state
handling (operators, priming, anti-windup) and run the laws' compiled twins
(``control_kernels``) column by column. A column equals the single controller on floats to
round-off (``test_batch_control.py``). The flight packages never load them, nor numba.
"""

from __future__ import annotations

import numpy as np

from slung_control.core.controller import CascadeController, ControllerConfig, ControllerOutput
from slung_control.core.law import any_of
from slung_control.core.smc import SlidingModeController

from .control_kernels import (
    attitude_torques_columns,
    cascade_controller_columns,
    cascade_law_columns,
    rows_of,
    sliding_mode_law_columns,
)


class _GainRows:
    """A controller's ``gains`` as (len, N) rows, built once per batch size (they hold a run)."""

    gains: tuple
    _gain_rows: np.ndarray | None = None

    def _rows(self, n: int) -> np.ndarray:
        if self._gain_rows is None or self._gain_rows.shape[1] != n:
            self._gain_rows = rows_of(self.gains, n)
        return self._gain_rows


class BatchCascadeController(_GainRows, CascadeController):
    """``CascadeController`` (io, fo) of a swarm: gains, inputs and outputs with a batch axis."""

    def step(self, setpoint, position, quaternion, body_rates) -> ControllerOutput:
        """``CascadeController.step``; after the first, to one setpoint, in one compiled call."""
        if (
            self._primed
            and self.bank.stacked is not None
            and all(type(v) is float for v in setpoint)  # noqa: E721
        ):
            return self._step_columns(setpoint, position, quaternion, body_rates)
        return super().step(setpoint, position, quaternion, body_rates)

    def _law(self, errors, outputs, quaternion) -> tuple:
        return cascade_law_columns(
            self._rows(outputs.shape[1]), self.limits, errors, outputs, quaternion
        )

    def _step_columns(self, setpoint, position, quaternion, body_rates) -> ControllerOutput:
        """Run ``step``'s lines column by column: the nine operators, the law, the commit.

        The stacked operators' state advances in place (the integrators' anti-windup mask
        applied as ``OperatorBank.commit`` does).
        """
        coeffs, state = self.bank.stacked.arrays()
        n = coeffs.shape[2] // len(self.bank.operators)
        law = cascade_controller_columns(
            coeffs,
            state,
            self._rows(n),
            self.limits,
            setpoint,
            position,
            self.derivative_on_error,
            quaternion,
            body_rates,
        )
        thrust, torque, force, p, i, d, frozen, saturated, attitude_error, errors = law
        return ControllerOutput(
            thrust, torque, force, errors, attitude_error, p, i, d, saturated, any_of(frozen)
        )


class BatchSlidingModeController(_GainRows, SlidingModeController):
    """``SlidingModeController`` of a swarm: its law and level torques compiled per column."""

    def _law(self, errors, velocity, quaternion, body_rates) -> tuple:
        return sliding_mode_law_columns(
            self._rows(velocity[0].shape[0]), self.limits, errors, velocity, quaternion, body_rates
        )

    def _level(self, angles, body_rates) -> tuple:
        return attitude_torques_columns(
            self._rows(angles[0].shape[0]), self.limits, angles, body_rates
        )


def make_batch_controller(
    config: ControllerConfig,
) -> BatchCascadeController | BatchSlidingModeController:
    """Return the swarm's controller of ``config.mode`` (its gains (N,) arrays): io, fo or smc."""
    if config.mode in ("io", "fo"):
        return BatchCascadeController(config)
    if config.mode == "smc":
        return BatchSlidingModeController(config)
    raise ValueError(f"mode '{config.mode}' has no batch law (it flies one vehicle at a time)")
