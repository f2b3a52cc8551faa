#!/usr/bin/env python3
"""Benchmark (not a test): what a radargram's trace costs against gprMax's own solving.

The models are those of ``gpr_terrain``'s first line (400 MHz, its terrain and two pipes, the
antenna 0.5 m above the ground), built by the same core as ``slung survey radargram``:

- gprMax's floor: ``python -m gprMax -n N --geometry-fixed`` on N copies of one model, the
  cheapest way gprMax itself runs many models (no geometry rebuilt between them): its wall
  time against the sum of its "Time taken" (the solving);
- slung's chunk: N distinct models (the antenna moving along the line) in one gprMax process
  (``radar_run.solve_chunk``): wall time against the same sum;
- Dask: the same traces in chunks on 1 worker × 2 threads and on 2 workers × 1 thread, and the
  speed-up; from it the cluster time of a 30-minute survey.

Usage: python bench/radar.py [traces a chunk] [chunks]
"""

from __future__ import annotations

import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

from slung_model.subsurface import subsurface_from_dict
from slung_model.terrain import terrain_from_parameters
from slung_survey.core.radar_model import (
    C0,
    RadarSettings,
    TracePlace,
    common_commands,
    input_file,
    layer_materials,
    model_grid,
    trace_commands,
)
from slung_survey.core.radar_run import GPRMAX_COMMAND, _solving_seconds, solve_chunks

CHUNK = int(sys.argv[1]) if len(sys.argv) > 1 else 16
CHUNKS = int(sys.argv[2]) if len(sys.argv) > 2 else 4
SCENARIO = pathlib.Path(__file__).parents[1] / "src/slung_bringup/scenarios/gpr_terrain.yaml"
FLAGS = ("--allow-underresolved", "--hide-progress-bars")  # its PVC pipe holds water


def models(count: int):
    """Return the grid and ``count`` traces' commands along line 1, 5 cm apart."""
    data = yaml.safe_load(SCENARIO.read_text())
    terrain = terrain_from_parameters(data["nodes"]["plant"])
    subsurface = subsurface_from_dict(data["subsurface"])
    settings = RadarSettings()
    x = 1.2 + 0.05 * np.arange(count)
    ground = terrain.height_at(x, np.full(count, 0.5))
    grid = model_grid(settings, subsurface, 0.5, 0.4)
    common = common_commands(grid, settings, "bench") + layer_materials(subsurface)
    traces = [
        trace_commands(
            TracePlace(np.array([xi, 0.5, g + 0.5]), np.array([1.0, 0.0])),
            grid,
            settings,
            terrain,
            subsurface,
        )
        for xi, g in zip(x, ground)
    ]
    return grid, common, traces


def cell_steps(grid) -> float:
    """Return the model's cells × time steps (2-D, Courant limit)."""
    cells = round(grid.width / grid.cell) * round(grid.height / grid.cell)
    return cells * grid.window / (grid.cell / (C0 * math.sqrt(2.0)))


def run_gprmax(folder: pathlib.Path, text: str, count: int, *extra: str) -> tuple[float, float]:
    """Return (wall, Σ solving) of one gprMax process on ``text``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "model.in").write_text(text)
    env = {**os.environ, "OMP_NUM_THREADS": str(os.cpu_count() or 1)}
    start = time.perf_counter()
    done = subprocess.run(
        [*GPRMAX_COMMAND, "model.in", "-n", str(count), *FLAGS, *extra],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return time.perf_counter() - start, _solving_seconds(done.stdout + done.stderr)


def dask_wall(folder: pathlib.Path, chunks, workers: int) -> float:
    start = time.perf_counter()
    results, failures = solve_chunks(
        [(folder / f"w{workers}", i, text, n, first) for i, (text, n, first) in enumerate(chunks)],
        workers,
        command=(*GPRMAX_COMMAND, "--allow-underresolved"),
    )
    assert not failures, failures
    return time.perf_counter() - start


def main() -> None:
    grid, common, traces = models(CHUNK * CHUNKS)
    steps = cell_steps(grid)
    print(
        f"model: {round(grid.width / grid.cell)} × {round(grid.height / grid.cell)} cells of "
        f"{grid.cell * 1000:.0f} mm, {grid.window * 1e9:.1f} ns "
        f"({steps / 1e6:.0f} M cell-steps); {os.cpu_count()} cores"
    )
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        same = input_file(common, [traces[0]] * CHUNK)
        wall, solving = run_gprmax(tmp / "fixed", same, CHUNK, "--geometry-fixed")
        print(
            f"gprMax's floor, -n {CHUNK} --geometry-fixed: {wall:.1f} s wall, {solving:.1f} s "
            f"solving ({wall / solving:.2f}×); {steps * CHUNK / solving / 1e6:.0f} Mcells/s"
        )
        moving = input_file(common, traces[:CHUNK])
        wall, solving = run_gprmax(tmp / "moving", moving, CHUNK)
        print(
            f"slung's chunk of {CHUNK} distinct models: {wall:.1f} s wall, {solving:.1f} s "
            f"solving ({wall / solving:.2f}×); {CHUNK / wall:.2f} traces/s"
        )
        chunks = [
            (input_file(common, traces[i : i + CHUNK]), CHUNK, i + 1)
            for i in range(0, len(traces), CHUNK)
        ]
        one = dask_wall(tmp, chunks, 1)
        two = dask_wall(tmp, chunks, 2)
        n = len(traces)
        print(
            f"Dask, {n} traces in {len(chunks)} chunks: 1 worker × 2 threads {one:.1f} s "
            f"({n / one:.2f} traces/s), 2 workers × 1 thread {two:.1f} s ({n / two:.2f} "
            f"traces/s): speed-up {one / two:.2f}"
        )
        per_core = two * 2 / n
        survey = 30 * 60 * 20 * 0.8  # 30 min at 20 traces/s, 80 % of it on the lines
        print(
            f"a 30-minute survey ({survey:.0f} traces): {survey * per_core / 2 / 3600:.1f} h "
            f"on these 2 cores; {survey * per_core / 64 / 60:.0f} min on 64 such cores"
        )


if __name__ == "__main__":
    main()
