"""Studies on a real Dask cluster: a scheduler and two worker processes on localhost.

The cluster is started the way a lab starts one (``dask scheduler`` + ``dask worker``, here as
``python -m distributed.cli...`` of this environment) and reached through ``--scheduler``.
"""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import distributed
import numpy as np
import pytest

from slung_bringup.core.bagio import read_bag
from slung_bringup.core.scenario import load_scenario
from slung_cli.main import main
from slung_cli.testing import SHORT_STEP, WITHOUT_SENSING, comparable, set_arguments
from slung_experiments.graph_tasks import GraphJob, domain_ids, run_graph_jobs
from slung_experiments.tune import load_bounds, tuning_problem
from slung_ros import domains
from slung_tuning.cluster import SwarmEvaluator, dask_client

SHORT = SHORT_STEP


def _start(module: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", f"distributed.cli.{module}", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """Address of a scheduler with two single-threaded workers (each under a nanny)."""
    file = tmp_path_factory.mktemp("dask") / "scheduler.json"
    common = ("--no-dashboard", "--dashboard-address", ":0")
    procs = [
        _start(
            "dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            *common,
            "--scheduler-file",
            str(file),
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        for i in range(2):
            procs.append(
                _start("dask_worker", address, "--nthreads", "1", "--name", f"w{i}", *common)
            )
        with distributed.Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in reversed(procs):
            os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            proc.wait(timeout=30)


def _tune(out: pathlib.Path, *cluster: str) -> dict:
    overrides = set_arguments(SHORT)
    code = main(
        [
            "tune",
            "--controller",
            "io",
            "--swarm",
            "6",
            "--iterations",
            "2",
            "--seed",
            "3",
            *cluster,
            *overrides,
            "--out",
            str(out / "gains.yaml"),
        ]
    )
    assert code == 0
    return json.loads((out / "tune.json").read_text())


def test_a_seeded_tuning_on_the_cluster_equals_the_local_one(scheduler, tmp_path):
    remote = _tune(tmp_path / "remote", "--scheduler", scheduler)
    local = _tune(tmp_path / "local", "--workers", "1")
    assert remote["cluster"]["workers"] == 2 and local["cluster"]["workers"] == 1
    assert remote["history"] == local["history"] and remote["gains"] == local["gains"]
    assert remote["best_cost"] < remote["initial_cost"]  # the tuning did improve on its start


def test_a_lost_worker_is_replaced_and_the_costs_are_unchanged(scheduler):
    problem = tuning_problem(load_scenario("thesis_step", ["duration=20", "step_time=1"]), "io")
    names, lower, upper = load_bounds("io")
    # blocks that fly long enough (~1 s each) to be seen busy and killed mid-flight: particles
    # near the default gains fly the whole 20 s (most drawn anywhere in the bounds fail early)
    flat = problem.controller.gains.to_flat()
    start = np.clip([flat[n] for n in names], lower, upper)
    positions = start * np.random.default_rng(5).uniform(0.9, 1.1, (300, len(names)))
    expected = problem.evaluate(names, positions)  # one batch, in this process, no Dask
    with distributed.Client(scheduler) as client:
        evaluate = SwarmEvaluator(problem, names, client)
        assert evaluate.blocks == 2
        result: dict = {}
        worker = threading.Thread(target=lambda: result.update(costs=evaluate(positions)))
        worker.start()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if len(busy) == 2:
                break
            time.sleep(0.01)
        assert len(busy) == 2, "both workers should be flying a block"
        pids = client.run(os.getpid)
        os.kill(pids[busy[0]], signal.SIGKILL)  # its nanny starts a new worker
        worker.join(timeout=120)
        assert not worker.is_alive()
    np.testing.assert_array_equal(result["costs"], expected)
    assert np.isfinite(expected).any()


def test_graph_runs_on_workers_each_in_its_own_domain(tmp_path):
    # two identical runs at once on two workers: in one shared domain each node would hear both
    # plants (twice the states, a broken lockstep); in their own domains they fly alike
    base = 40
    jobs = [
        GraphJob(
            "thesis_step",
            str(tmp_path / name),
            ("duration=2",),
            ("--no-figures", *WITHOUT_SENSING),
        )
        for name in ("a", "b")
    ]
    first, last = domains.span()
    assert domain_ids(first + 3, 2) == [first + 3, first + 4]
    assert domain_ids(last, 2) == [last, first]  # wraps within the span
    with dask_client(workers=2) as client:
        a, b = run_graph_jobs(client, jobs, base)
    assert "error" not in a and "error" not in b, (a, b)
    assert comparable(a) == comparable(b)
    assert a["missed_steps"] == 0 and a["sim_time_s"] == pytest.approx(2.0)
    stamps = [
        (m.msg.header.stamp.sec, m.msg.header.stamp.nanosec)
        for m in read_bag(tmp_path / "a" / "bag", ["/slung/state"])
    ]
    assert len(stamps) == 201  # 100 Hz of state for 2 s, t = 0 included: nobody else's states
    assert all(later > earlier for earlier, later in zip(stamps, stamps[1:]))
