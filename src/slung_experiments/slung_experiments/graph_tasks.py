"""Graph runs as Dask tasks: ``slung run`` in a child process of a worker, in its own ROS domain.

``slung sweep`` and the ROS check of ``slung compare`` fly several whole graphs; each is one task
on the study's cluster. A task starts ``slung run`` exactly as a user would (so the graph, its
layout, bag and summary are the command's own), in a ROS domain no other task of the study uses,
so two runs on one machine cannot hear each other. The child dies with the worker thread that
waits for it (``PR_SET_PDEATHSIG``): when Dask loses a worker and runs its task again elsewhere,
no orphaned run is left writing the same directory in the same domain.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import json
import pathlib
import subprocess
import sys
from typing import Any

from slung_bringup.children import as_child_process
from slung_ros import domains


@dataclass(frozen=True)
class GraphJob:
    """One ``slung run``: scenario name, ``--set`` overrides, output directory, extra flags."""

    scenario: str
    out: str
    overrides: tuple[str, ...] = ()
    flags: tuple[str, ...] = field(default_factory=tuple)

    def command(self, domain_id: int) -> list[str]:
        """Return the ``slung run`` command line of this job in ``domain_id``."""
        cmd = [sys.executable, "-m", "slung_cli.main", "run", self.scenario]
        cmd += ["--out", self.out, "--force", "--domain-id", str(domain_id), *self.flags]
        for setting in self.overrides:
            cmd += ["--set", setting]
        return cmd


def domain_ids(base: int, count: int) -> list[int]:
    """Return ``count`` distinct ROS domain ids from ``base`` on, wrapping within the span."""
    size = domains.span_size()
    if count > size:
        raise ValueError(f"{count} concurrent graph runs need more than the {size} domains")
    first = domains.span()[0]
    return [domains.domain_at(base - first + i) for i in range(count)]


def run_graph_job(job: GraphJob, domain_id: int) -> dict[str, Any]:
    """One Dask task: run ``job``; return its ``summary.json``, or ``{"error": why}``."""
    done = subprocess.run(
        job.command(domain_id),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=functools.partial(as_child_process, None),
        check=False,
    )
    summary = pathlib.Path(job.out) / "summary.json"
    if done.returncode == 0 and summary.exists():
        return json.loads(summary.read_text())
    tail = (done.stdout or "").strip().splitlines()[-1:] or [""]
    return {"error": f"slung run exited with {done.returncode}: {tail[0]}"}


def run_graph_jobs(client, jobs: list[GraphJob], base_domain: int) -> list[dict[str, Any]]:
    """Run ``jobs`` on ``client``'s cluster, each in its own domain; summaries in job order."""
    futures = [
        client.submit(run_graph_job, job, domain, pure=False)
        for job, domain in zip(jobs, domain_ids(base_domain, len(jobs)))
    ]
    return client.gather(futures)
