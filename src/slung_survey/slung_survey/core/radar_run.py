"""Solving a survey's traces with gprMax, chunk by chunk, on Dask; resumable. ROS-free.

gprMax runs as its own program (``python -m gprMax FILE -n N``, never imported): one process
solves a chunk of ``N`` traces, so its start-up (about 1.5 s) is paid once a chunk, not once a
trace. A chunk's traces land in ``chunk<i>.npz`` (samples × traces, float32; dt) by an atomic
rename, so a chunk file is either whole or absent: a run stopped or failed part-way resumes
with the chunks that are missing. Each Dask worker runs one gprMax at a time with
``OMP_NUM_THREADS`` = cores ÷ workers, so that workers × threads never exceed the cores (a
model slows several-fold when it has to share them).
"""

from __future__ import annotations

from dataclasses import dataclass
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np

#: How gprMax is started when the user does not say (this interpreter's installed package).
GPRMAX_COMMAND = (sys.executable, "-m", "gprMax")
#: The receiver's field (2-D TMz: Ez), as gprMax writes it.
FIELD = "rxs/rx1/Ez"
LOG_TAIL = 12  # lines of gprMax's output a failure quotes


class RadarRunError(RuntimeError):
    """gprMax is missing or failed on a chunk; the message says which traces and why."""


@dataclass(frozen=True)
class ChunkResult:
    """What solving one chunk took."""

    index: int
    path: str
    seconds: float  # wall time of the gprMax process
    solving: float  # gprMax's own "Time taken" summed over the chunk's models [s]
    resumed: bool  # the chunk was already on disk


def gprmax_available(command: tuple[str, ...] = GPRMAX_COMMAND) -> str | None:
    """Return None when gprMax starts, else why not."""
    try:
        done = subprocess.run(
            [*command, "--help"], capture_output=True, text=True, timeout=120, check=False
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"cannot start gprMax ({' '.join(command)}): {exc}"
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-1:]
        return (
            f"gprMax is not installed for {command[0]} ({' '.join(tail)}); install the radar "
            "extra: pip install -r requirements/radar.txt"
        )
    return None


def chunk_path(folder: pathlib.Path, index: int) -> pathlib.Path:
    """Return where chunk ``index``'s traces are kept."""
    return folder / f"chunk{index:04d}.npz"


def _solving_seconds(log: str) -> float:
    """Sum gprMax's "Time taken: X seconds" lines (one a model)."""
    total = 0.0
    for line in log.splitlines():
        if line.strip().startswith("Time taken:"):
            try:
                total += float(line.split(":", 1)[1].split()[0])
            except (ValueError, IndexError):
                continue
    return total


def _read_models(work: pathlib.Path, stem: str, count: int) -> tuple[np.ndarray, float]:
    """Return the models' receiver traces (samples × models) and their sample interval [s]."""
    import h5py

    paths = [work / f"{stem}{i}.h5" for i in range(1, count + 1)]
    if count == 1 and not paths[0].exists():
        paths = [work / f"{stem}.h5"]
    columns, dt = [], None
    for path in paths:
        with h5py.File(path, "r") as f:
            columns.append(np.asarray(f[FIELD], dtype=np.float32))
            dt = float(f.attrs["dt"])
    return np.column_stack(columns), dt


def solve_chunk(
    folder: str,
    index: int,
    text: str,
    count: int,
    first_trace: int,
    threads: int = 1,
    command: tuple[str, ...] = GPRMAX_COMMAND,
) -> ChunkResult:
    """Solve one chunk's ``count`` models (gprMax input ``text``) into ``chunk_path``.

    Raises ``RadarRunError`` naming the chunk's traces and quoting gprMax's last lines.
    """
    out = chunk_path(pathlib.Path(folder), index)
    if out.exists():
        return ChunkResult(index, str(out), 0.0, 0.0, True)
    work = pathlib.Path(folder) / f"chunk{index:04d}.work"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    (work / "model.in").write_text(text)
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
    start = time.perf_counter()
    done = subprocess.run(
        [*command, "model.in", "-n", str(count), "--hide-progress-bars"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    seconds = time.perf_counter() - start
    log = done.stdout + done.stderr
    (work / "gprmax.log").write_text(log)
    traces = f"traces {first_trace}–{first_trace + count - 1}"
    if done.returncode != 0:
        tail = "\n    ".join(log.strip().splitlines()[-LOG_TAIL:])
        raise RadarRunError(f"gprMax failed on chunk {index} ({traces}):\n    {tail}")
    try:
        data, dt = _read_models(work, "model", count)
    except (OSError, KeyError) as exc:
        raise RadarRunError(
            f"gprMax wrote no readable output for chunk {index} ({traces}): {exc}"
        ) from exc
    partial = out.with_suffix(".partial.npz")
    np.savez(partial, data=data, dt=dt)
    partial.replace(out)
    shutil.rmtree(work, ignore_errors=True)
    return ChunkResult(index, str(out), seconds, _solving_seconds(log), False)


def solve_chunks(
    chunks: list[tuple[pathlib.Path, int, str, int, int]],
    workers: int,
    scheduler: str | None = None,
    command: tuple[str, ...] = GPRMAX_COMMAND,
    progress=None,
) -> tuple[list[ChunkResult], list[str]]:
    """Solve ``chunks`` on Dask; return the results and the failures' messages.

    A chunk is (folder, index, gprMax input text, models, first trace number).

    On a ``LocalCluster`` of ``workers`` processes unless a ``scheduler`` address is given. A
    failed chunk does not stop the others: its message is returned, and a rerun solves it.
    """
    from distributed import Client, LocalCluster, as_completed

    cores = os.cpu_count() or 1
    threads = max(1, cores // max(workers, 1))
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=40,
        )
    results, failures = [], []
    with Client(scheduler or cluster) as client:
        futures = [
            client.submit(
                solve_chunk, str(folder), i, text, count, first, threads, command, pure=False
            )
            for folder, i, text, count, first in chunks
        ]
        for future in as_completed(futures):
            try:
                result = future.result()
            except RadarRunError as exc:
                failures.append(str(exc))
            else:
                results.append(result)
            if progress is not None:
                progress(1)
    if cluster is not None:
        cluster.close()
    return sorted(results, key=lambda r: r.index), failures
