"""One VLP-16 revolution cast while the drone flies it, a range of columns at a time. ROS-free.

A revolution's cloud exists only once the revolution is over, and in lockstep with the payload
controller the loop waits for the detection made from it. Casting each range of firing columns
as soon as the states cover it leaves only the last range for the revolution's end. The columns
do not interact and the range noise is drawn once per revolution and sliced, so the scan is the
one ``cast`` of the whole revolution would return, to the bit (tested).
"""

from __future__ import annotations

import bisect

import numpy as np

from .vlp16 import Scan, ScanPattern, SceneConfig, Vlp16Config, cast, interpolate_trajectory

#: Columns are cast once this much of the revolution is covered by states [s].
CHUNK_S = 0.01


class RevolutionCaster:
    """States (stamp, drone xyz, quaternion wxyz, payload xyz) in, whole revolutions out."""

    def __init__(
        self,
        pattern: ScanPattern,
        sensor: Vlp16Config,
        scene: SceneConfig,
        rng: np.random.Generator,
        period_ns: int,
    ) -> None:
        self.pattern, self.sensor, self.scene, self.rng = pattern, sensor, scene, rng
        self.period_ns = period_ns
        self._chunk = max(1, int(np.searchsorted(pattern.column_time, CHUNK_S)))
        self._states: list[tuple] = []
        self._stamps: list[int] = []
        self._start_ns: int | None = None
        self._noise = np.zeros(0)
        self._done = 0  # columns of the revolution cast so far
        self._parts: list[Scan] = []

    def add(self, state: tuple) -> list[tuple[int, Scan]]:
        """Take one state; return the (start stamp, scan) of each revolution it completes.

        A state not newer than the last is ignored (a re-publication).
        """
        stamp = int(state[0])
        if self._stamps and stamp <= self._stamps[-1]:
            return []
        self._states.append(state)
        self._stamps.append(stamp)
        if self._start_ns is None:
            self._begin(stamp)
        finished = []
        while stamp >= self._start_ns + self.period_ns:
            finished.append((self._start_ns, self._finish()))
            self._begin(self._start_ns + self.period_ns)
        covered = (stamp - self._start_ns) * 1e-9
        ready = int(np.searchsorted(self.pattern.column_time, covered, side="right"))
        if ready - self._done >= self._chunk:
            self._cast(ready)
        return finished

    def _begin(self, start_ns: int) -> None:
        """Start the revolution at ``start_ns``: its noise, and only the states it can need."""
        self._start_ns = start_ns
        shape = self.pattern.direction.shape[:2]
        self._noise = self.rng.normal(0.0, self.sensor.range_noise, shape)
        self._done, self._parts = 0, []
        keep = max(0, bisect.bisect_right(self._stamps, start_ns) - 1)
        del self._states[:keep], self._stamps[:keep]

    def _finish(self) -> Scan:
        """Cast the columns left and return the whole revolution."""
        self._cast(len(self.pattern.column_time))
        return Scan.join(self._parts)

    def _cast(self, stop: int) -> None:
        """Cast columns ``_done``..``stop`` − 1 on the states around them."""
        start = self._done
        if stop <= start:
            return
        first_ns = self._start_ns + self.pattern.column_time[start] * 1e9
        first = max(0, bisect.bisect_right(self._stamps, first_ns) - 1)
        states = np.array(self._states[first:])
        t = (states[:, 0] - self._start_ns) * 1e-9
        trajectory = interpolate_trajectory(
            t,
            states[:, 1:4],
            states[:, 4:8],
            states[:, 8:11],
            self.pattern.column_time[start:stop],
        )
        part = cast(
            self.pattern.columns(start, stop),
            trajectory,
            self.sensor,
            self.scene,
            self.rng,
            self._noise[start:stop],
        )
        self._parts.append(part)
        self._done = stop
