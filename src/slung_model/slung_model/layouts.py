"""The row layouts of the compiled kernels' output arrays, named in one place, ROS-free.

A kernel fills a (rows,) or (rows, N) float array, one quantity after another; the Python side
reads it back by name. Each layout lists its quantities and their widths in the order a kernel
writes them, so an index into an output array is never a bare number: ``VEHICLE_STEP["state"]``
is the slice of the vehicle's new state, ``VEHICLE_STEP.start("tension")`` the tension's row.
"""

from __future__ import annotations

from typing import Any


class RowLayout:
    """Named, consecutive rows of an output array: ``(name, width)`` in writing order."""

    def __init__(self, *fields: tuple[str, int]):
        self.names = tuple(name for name, _ in fields)
        self._slices: dict[str, slice] = {}
        start = 0
        for name, width in fields:
            self._slices[name] = slice(start, start + width)
            start += width
        self.rows = start

    def __getitem__(self, name: str) -> slice:
        """Return the rows of ``name``."""
        return self._slices[name]

    def start(self, name: str) -> int:
        """Return the first row of ``name`` (for a kernel: a compile-time constant)."""
        return self._slices[name].start

    def then(self, *fields: tuple[str, int]) -> RowLayout:
        """Return this layout with ``fields`` appended after its rows."""
        own = ((n, self._slices[n].stop - self._slices[n].start) for n in self.names)
        return RowLayout(*own, *fields)

    def split(self, out: Any) -> tuple:
        """Return the rows of ``out`` per quantity: a width-1 one as its row, others as tuples."""
        rows = tuple(out)
        parts = []
        for name in self.names:
            s = self._slices[name]
            parts.append(rows[s.start] if s.stop - s.start == 1 else rows[s])
        return tuple(parts)


#: ``slung_sim.core.dynamics_kernels.vehicle_step``: the state after the period (thesis eq.
#: 4.28's 17 rows of ``dynamics``), the drone's acceleration and the cable tension at it
VEHICLE_STEP = RowLayout(("state", 17), ("drone_acceleration", 3), ("tension", 1))
#: the cascade law (``controller.cascade_law``) of a batch column: thrust, torques, position
#: forces, their P, I and D parts, the attitude error
CASCADE_LAW = RowLayout(
    ("thrust", 1),
    ("torque", 3),
    ("force", 3),
    ("p", 3),
    ("i", 3),
    ("d", 3),
    ("attitude_error", 3),
)
#: the batch cascade controller's step: the law's rows, then the position errors
CASCADE_CONTROLLER = CASCADE_LAW.then(("position_error", 3))
#: the sliding-mode law (``smc.sliding_mode_law``): thrust, torques, the commanded acceleration,
#: the attitude error, the equivalent and the switching parts of the attitude control
SLIDING_MODE_LAW = RowLayout(
    ("thrust", 1),
    ("torque", 3),
    ("acceleration", 3),
    ("attitude_error", 3),
    ("equivalent", 3),
    ("switching", 3),
)
#: ``smc.attitude_torques`` to level attitude: torques, attitude error
LEVEL_TORQUES = RowLayout(("torque", 3), ("attitude_error", 3))
