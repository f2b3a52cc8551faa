"""Whether two sets of runs give the same results, key by key: a refactor changed no behaviour.

Usage: python tools/same_summaries.py BEFORE AFTER

BEFORE and AFTER are folders of runs with the same layout (each run a folder holding
``summary.json``, a compare holding ``compare.json``). Every JSON value is compared exactly, key
by key, except what depends on the machine or the place: wall times, real-time factors, the
Dask cluster's description, the tracker's processing latencies (wall clock), paths. Prints each
difference; exits 1 if there is one.
"""

from __future__ import annotations

import json
import pathlib
import sys
from typing import Any

#: Keys whose values depend on the machine, its load or where the run was written.
MACHINE_KEYS = {"real_time_factor", "bag", "cluster", "plant_spans_s", "tunings", "out"}


def machine_dependent(key: str) -> bool:
    """Whether ``key`` holds a wall-clock figure (times, latencies) or a place."""
    return (
        key in MACHINE_KEYS
        or "wall" in key
        or "latency" in key
        or key.endswith(("_lag_ms", "_path"))
    )


def differences(before: Any, after: Any, where: str = "") -> list[str]:
    """Return a line per value that differs between ``before`` and ``after``."""
    if isinstance(before, dict) and isinstance(after, dict):
        found = []
        for key in sorted(set(before) | set(after)):
            if machine_dependent(key):
                continue
            if key not in before or key not in after:
                found.append(f"{where}.{key}: only in {'after' if key in after else 'before'}")
                continue
            found += differences(before[key], after[key], f"{where}.{key}")
        return found
    if isinstance(before, list) and isinstance(after, list):
        if len(before) != len(after):
            return [f"{where}: {len(before)} items before, {len(after)} after"]
        return [
            d
            for i, (b, a) in enumerate(zip(before, after))
            for d in differences(b, a, f"{where}[{i}]")
        ]
    return [] if before == after else [f"{where}: {before!r} before, {after!r} after"]


def main(before_dir: str, after_dir: str) -> int:
    before, after = pathlib.Path(before_dir), pathlib.Path(after_dir)
    files = sorted(
        p.relative_to(before)
        for name in ("summary.json", "compare.json")
        for p in before.rglob(name)
    )
    if not files:
        print(f"no summary.json or compare.json under {before}")
        return 1
    found = 0
    for relative in files:
        other = after / relative
        if not other.exists():
            print(f"{relative}: missing after")
            found += 1
            continue
        lines = differences(
            json.loads((before / relative).read_text()), json.loads(other.read_text())
        )
        found += len(lines)
        print(f"{relative}: {'the same' if not lines else f'{len(lines)} differences'}")
        for line in lines:
            print(f"  {line}")
    return 1 if found else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    raise SystemExit(main(sys.argv[1], sys.argv[2]))
