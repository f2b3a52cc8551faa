#!/usr/bin/env python3
"""Print the pipes' location errors of several ``slung survey locate`` outputs, per georeference.

For each georeference (payload estimate, drone + hang, plan) and each pipe crossing (line,
pipe): the median over the runs given of the horizontal and crown-depth errors, then the worst
crossing's median and how many crossings each run found. docs/radar.md's tables come from it.

Usage: python tools/radar_table.py LOCATE_DIR [LOCATE_DIR ...]
"""

from __future__ import annotations

import json
import pathlib
import statistics
import sys

SOURCES = ("payload", "drone", "plan")


def crossings(folder: pathlib.Path) -> dict[tuple[str, str, int], dict]:
    """Return each (georeference, line, pipe) finding of one locate output."""
    rows = json.loads((folder / "locate.json").read_text())["pipes"]
    found = {}
    for row in rows:
        if row["horizontal_error_m"] is None:
            continue
        key = (row["georeference"], row["line"], row["pipe"])
        found.setdefault(key, row)  # the strongest finding of that pipe on that line
    return found


def main(folders: list[str]) -> None:
    runs = [crossings(pathlib.Path(f)) for f in folders]
    keys = sorted({k for run in runs for k in run})
    print(
        "| georeference | line | pipe | horizontal error (median, cm) | crown depth error "
        "(median, cm) | found in |"
    )
    print("|---|---|---|---|---|---|")
    worst = {}
    for key in keys:
        found = [run[key] for run in runs if key in run]
        horizontal = statistics.median(100 * r["horizontal_error_m"] for r in found)
        depth = statistics.median(100 * r["depth_error_m"] for r in found)
        print(
            f"| {key[0]} | {key[1]} | {key[2]} | {horizontal:.1f} | {depth:+.1f} | "
            f"{len(found)}/{len(runs)} runs |"
        )
        w = worst.setdefault(key[0], [0.0, 0.0, 0])
        w[0], w[1], w[2] = max(w[0], horizontal), max(w[1], abs(depth)), w[2] + len(found)
    print()
    lines = {k[1] for k in keys}
    for source in SOURCES:
        if source in worst:
            h, d, n = worst[source]
            print(
                f"{source}: worst crossing's median {h:.1f} cm across, {d:.1f} cm in crown "
                f"depth; {n} of {2 * len(lines) * len(runs)} crossings found"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
