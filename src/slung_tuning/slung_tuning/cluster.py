"""Evaluation on Dask distributed: a LocalCluster sized to the machine, or an existing cluster.

Every offline study (``slung tune``, ``compare``, ``sweep``) evaluates through a
``distributed.Client``. Without ``--scheduler`` it is an embedded LocalCluster, one single-threaded
worker process per core this process may use (Dask's nanny sets OMP/OpenBLAS threads to 1 in
each); with ``--scheduler tcp://HOST:PORT`` it is a lab's cluster (``dask scheduler`` +
``dask worker``). A swarm is cut into contiguous blocks, one task per block; each column of a
block is an independent vehicle with the same noise draws, so the costs do not depend on how the
swarm is cut or where a block runs. A worker lost mid-task is replaced by Dask, which runs the
task again on another worker (``distributed.scheduler.allowed-failures``); a task that raises is
retried ``RETRIES`` times.
"""

from __future__ import annotations

from contextlib import contextmanager
import logging
import os
import platform
from typing import Any, Iterator

import numpy as np

from .tuning import TuningProblem

RETRIES = 2


def machine_workers() -> int:
    """Return the number of cores this process may run on (the LocalCluster's worker count)."""
    return len(os.sched_getaffinity(0))


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """Yield a Client of ``scheduler``, or of a LocalCluster of ``workers`` processes."""
    from distributed import Client, LocalCluster

    if scheduler:
        if workers is not None:
            raise ValueError("--workers sizes the local cluster; it does not apply to --scheduler")
        with Client(scheduler, timeout="30s") as client:
            yield client
        return
    count = machine_workers() if workers is None else workers
    if not (isinstance(count, int) and count >= 1):
        raise ValueError(f"parameter 'workers' must be an integer >= 1, got {workers!r}")
    with (
        LocalCluster(
            n_workers=count,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # its HTTP endpoints on a free port, never a clash
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def cluster_threads(client) -> int:
    """Return the number of task slots of ``client``'s cluster (at least 1)."""
    return max(1, sum(client.nthreads().values()))


def describe(client) -> dict[str, Any]:
    """Return what a study ran on: scheduler, workers, their threads, the client's machine."""
    threads = client.nthreads()
    return {
        "scheduler": client.scheduler.address,
        "workers": len(threads),
        "threads": sum(threads.values()),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}",
    }


def evaluate_block(problem: TuningProblem, names: list[str], positions: np.ndarray) -> np.ndarray:
    """One Dask task: eq. 6.46 for a block of the swarm, flown as one batch."""
    return problem.evaluate(names, positions)


class SwarmEvaluator:
    """The whole-swarm objective on a Dask cluster: one task per block of particles.

    ``blocks`` (default: the cluster's task slots when the evaluator is made) sets how many
    contiguous blocks the swarm is cut into. The problem travels inside each task (a few KiB),
    not as scattered data, so no worker's loss can take the only copy with it.
    """

    def __init__(
        self, problem: TuningProblem, names: list[str], client, blocks: int | None = None
    ):
        self.problem, self.names, self.client = problem, names, client
        self.blocks = blocks or cluster_threads(client)
        if not (isinstance(self.blocks, int) and self.blocks >= 1):
            raise ValueError(f"parameter 'blocks' must be an integer >= 1, got {blocks!r}")
        self.evaluations = 0

    def __call__(self, positions: np.ndarray) -> np.ndarray:
        """Costs of every row of ``positions``."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        self.evaluations += len(positions)
        parts = [b for b in np.array_split(positions, self.blocks) if len(b)]
        futures = [
            self.client.submit(
                evaluate_block, self.problem, self.names, part, pure=False, retries=RETRIES
            )
            for part in parts
        ]
        return np.concatenate(self.client.gather(futures))
