"""How ``slung run`` ends: what goes into ``--out`` after a completed, interrupted or failed run.

- Completed: the bag, ``summary.json``, ``report.md``, the figures and the animation.
- Interrupted by a signal: the bag is moved into ``--out`` first, so that it is there within a
  container's grace period (``SIGNAL_GRACE_S``; docker sends SIGKILL 10 s after SIGTERM); the
  summary and the report (no figures, no animation) follow — a SIGKILL meanwhile costs them,
  not the bag — and the run says ``slung report`` makes the rest.
- Failed after the flight started (a process died, the disk is full): what was recorded is kept,
  rebuilt if its recorder could not finish it, with a summary whose ``status`` is ``failed`` and
  whose ``status_detail`` names the process and its last error. Nothing is deleted.
- Refused before the flight (nothing recorded): the staging directory goes and ``--out`` stays
  as it was.
"""

from __future__ import annotations

import errno
import pathlib
import sys
import time
from typing import Callable

from slung_bringup.core.bagio import annotate_bag
from slung_bringup.core.reindex import reindex
from slung_bringup.core.topics import CUSTOM_DATA_KEY, PARAMETERS_TOPIC
from slung_bringup.outputs import RunDirectory

#: Seconds after a signal by which the bag is in ``--out`` and the run has ended.
SIGNAL_GRACE_S = 5.0

#: ``write_outputs(bag, out, figures, animate, final) -> int`` of the CLI.
Outputs = Callable[..., int]


def recorded(bag: pathlib.Path) -> bool:
    """Whether a run recorded anything into ``bag`` (an MCAP file with data in it)."""
    return any(f.stat().st_size > 0 for f in bag.glob("*.mcap")) if bag.is_dir() else False


def finish_interrupted(
    target: RunDirectory,
    staging: pathlib.Path,
    annotation: dict,
    signal_at: float | None,
    outputs: Outputs,
) -> None:
    """Move the interrupted run into ``--out`` now, then summarize it if that still fits."""
    bag = staging / "bag"
    annotate_bag(bag, annotation)
    target.replace_with(staging)  # the bag is safe in --out from here on
    final = target.path
    left = SIGNAL_GRACE_S - (time.monotonic() - (signal_at or time.monotonic()))
    print(
        f"  {final / 'bag'} in place {SIGNAL_GRACE_S - left:.1f} s after the signal; "
        f"figures and the animation: slung report {final} --force",
        file=sys.stderr,
    )
    try:
        outputs(final / "bag", final, figures=False, animate=False, final=final)
    except (OSError, ValueError, KeyError) as exc:  # e.g. stopped before the first state
        print(f"  no summary: {_why(exc)}", file=sys.stderr)


def finish_failed(
    target: RunDirectory,
    staging: pathlib.Path,
    annotation: dict,
    detail: str,
    outputs: Outputs,
) -> bool:
    """Keep what a failed run recorded in ``--out`` with a ``failed`` summary; False if none.

    A bag its recorder could not finish is rebuilt (``reindex``) first; on a full disk that may
    be impossible, and the bag is kept as it is, to be reindexed once there is room.
    """
    bag = staging / "bag"
    if not recorded(bag):
        target.discard(staging)
        return False
    if not (bag / "metadata.yaml").exists():
        try:
            reindex(bag, CUSTOM_DATA_KEY, PARAMETERS_TOPIC)
        except OSError as exc:
            print(
                f"  the bag could not be rebuilt ({_why(exc)}): slung bag reindex "
                f"{target.path / 'bag'} once there is room",
                file=sys.stderr,
            )
    try:
        annotate_bag(bag, {**annotation, "status": "failed", "status_detail": detail})
        outputs(bag, staging, figures=False, animate=False, final=target.path)
    except (OSError, ValueError, KeyError) as exc:
        print(f"  no summary: {_why(exc)}", file=sys.stderr)
    target.replace_with(staging)
    print(f"  what was recorded is in {target.path / 'bag'}", file=sys.stderr)
    return True


def _why(exc: Exception) -> str:
    if isinstance(exc, OSError) and exc.errno == errno.ENOSPC:
        return "no space left on device"
    return f"{type(exc).__name__}: {exc}"
