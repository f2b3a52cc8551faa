"""When the plant node advances: lockstep on motor commands, or free-running on wall time.

Both schedulers own a wall timer of the node and call back into it: ``advance()`` steps the
plant once, ``finished()`` tells whether it reached its end, ``republish()`` re-sends the current
outputs. The node itself only converts messages and counts.
"""

from __future__ import annotations

import time
from typing import Callable

from rclpy.node import Node


class LockstepScheduler:
    """Advance on the motor command for the current step; hold the last one after a timeout.

    The current outputs go out first once ``ready()`` holds (the run's recorder and VLP-16 see
    ``slung/state``), so every subscriber that was waited for gets the first step's messages
    exactly once, whatever the order in which the processes came up. If no command arrives
    within ``timeout`` wall seconds after the first one was seen, the plant advances with the
    last command held and ``missed`` counts it. Before the first command the current outputs
    are re-published at that period, so subscribers that joined late are served.
    """

    def __init__(
        self,
        node: Node,
        timeout: float,
        advance: Callable[[], None],
        finished: Callable[[], bool],
        republish: Callable[[], None],
        ready: Callable[[], bool] | None = None,
        may_advance: Callable[[], bool] | None = None,
    ):
        self._may_advance = may_advance
        self._waiting = False  # a command is here, the step waits for the recorder
        self.held_steps = 0  # steps that had to wait for the recorder
        self._timeout = timeout
        self._advance = advance
        self._finished = finished
        self._republish = republish
        self._node = node
        self.seen_command = False
        self.missed = 0
        self._last_advance_wall = time.monotonic()
        self._timer = node.create_timer(timeout, self._on_timeout)
        self._ready = ready
        self._held = False  # a command came before the first outputs went out
        # polls ``ready`` until the first outputs may go out (from the executor: the node that
        # owns this scheduler is complete by then)
        self._gate = node.create_timer(0.01, self._on_gate)

    def on_command(self) -> None:
        """Advance now: the command for the current step has arrived (held until ``ready``)."""
        if self._gate is not None:
            self._held = True
            return
        self.seen_command = True
        if self._may_advance is not None and not self._may_advance():
            self._waiting = True
            self.held_steps += 1
            return
        self._step()

    def on_progress(self) -> None:
        """Take the step that waited for the recorder, if it may go now."""
        if self._waiting and self._may_advance():
            self._waiting = False
            self._step()

    def _on_gate(self) -> None:
        if self._gate is None:  # a tick queued before the gate was destroyed (EventsExecutor)
            return
        if self._ready is None or self._ready():
            self._node.destroy_timer(self._gate)
            self._gate = None
            self._republish()
            self._last_advance_wall = time.monotonic()
            if self._held:
                self._held = False
                self.on_command()

    def _step(self) -> None:
        self._last_advance_wall = time.monotonic()
        self._advance()

    def _on_timeout(self) -> None:
        if (
            self._gate is not None
            or self._waiting
            or time.monotonic() - self._last_advance_wall < self._timeout
        ):
            return
        if not self.seen_command:
            self._republish()
            self._last_advance_wall = time.monotonic()
            return
        if self._finished():
            return
        self.missed += 1
        self._node.get_logger().warn(
            f"no motor command within {self._timeout} s: holding the last one "
            f"(missed_steps={self.missed})",
            throttle_duration_sec=1.0,
        )
        self._step()

    def stop(self) -> None:
        """Cancel the timeout timer."""
        self._timer.cancel()


class FreeRunningScheduler:
    """Step on a 1 ms wall timer so that sim time follows wall time × ``real_time_factor``.

    At most 10 ms of sim time per tick; when the machine cannot keep the factor, the schedule is
    re-based instead of piling up a backlog that would starve every other callback (``overruns``).
    """

    def __init__(
        self,
        node: Node,
        rate: float,
        real_time_factor: float,
        advance: Callable[[], None],
        finished: Callable[[], bool],
        now_ns: Callable[[], int],
    ):
        self._rtf = real_time_factor
        self._advance = advance
        self._finished = finished
        self._now_ns = now_ns
        self._max_steps_per_tick = max(1, int(round(0.01 * rate)))
        self._wall_start = time.monotonic()
        self._sim_at_wall_start = now_ns()
        self.overruns = 0
        self._timer = node.create_timer(0.001, self._on_tick)

    def on_command(self) -> None:
        """Do nothing: a command only replaces the held throttle, time drives the steps."""

    def _on_tick(self) -> None:
        due_ns = self._sim_at_wall_start + (time.monotonic() - self._wall_start) * self._rtf * 1e9
        for _ in range(self._max_steps_per_tick):
            if self._now_ns() + 1 > due_ns or self._finished():
                return
            self._advance()
        if self._now_ns() + 1 <= due_ns:
            self.overruns += 1
            self._wall_start = time.monotonic()
            self._sim_at_wall_start = self._now_ns()

    def stop(self) -> None:
        """Cancel the stepping timer (an executor can then go idle)."""
        self._timer.cancel()
