"""The row layouts of the compiled kernels' output arrays, named in one place, ROS-free.

A kernel fills a (rows,) or (rows, N) float array, one quantity after another; the Python side
reads it back by name. Each layout lists its quantities and their widths in the order a kernel
writes them, so an index into an output array is never a bare number: ``VEHICLE_STEP["state"]``
is the slice of the vehicle's new state, ``VEHICLE_STEP.start("tension")`` the tension's row.
"""

from __future__ import annotations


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


#: ``slung_sim.core.dynamics_kernels.vehicle_step``: the state after the period (thesis eq.
#: 4.28's 17 rows of ``dynamics``), the drone's acceleration and the cable tension at it
VEHICLE_STEP = RowLayout(("state", 17), ("drone_acceleration", 3), ("tension", 1))
