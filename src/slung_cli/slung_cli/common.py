"""What the commands share: the run's ROS domain, the scenario of ``--set``, Dask studies."""

from __future__ import annotations

import argparse
import importlib
import itertools
import os
import sys
import threading

from slung_bringup.core.scenario import ScenarioError, load_scenario
from slung_ros import domains

_RUNS_STARTED = itertools.count()


def default_domain_id() -> int:
    """Return a ROS domain for the next run: from the pid, and another for each further run.

    Runs started one after the other by one process (tests, scripts calling ``main``) then do
    not share a domain with what the previous run left in discovery.
    """
    return domains.domain_at(os.getpid() + next(_RUNS_STARTED))


def import_meanwhile(module: str) -> threading.Thread:
    """Import ``module`` in a background thread while this one waits on other processes.

    A run spends its start-up waiting for its container and for discovery; the summary's and the
    figures' imports (matplotlib, scipy.stats: about a second) fit there, instead of after the
    flight. A plain ``import`` later takes the module as loaded (or waits for the import to end).
    """
    thread = threading.Thread(
        target=importlib.import_module, args=(module,), name=f"import {module}", daemon=True
    )
    thread.start()
    return thread


def scenario_or_none(args: argparse.Namespace, command: str):
    """Return the scenario of ``args`` (name and --set overrides), or None after saying why."""
    try:
        return load_scenario(args.scenario, args.set)
    except ScenarioError as exc:
        print(f"slung {command}: {exc}", file=sys.stderr)
        return None


def node_overrides(sets: list[str], nodes: tuple[str, ...], who: str) -> dict | None:
    """Return ``--set NODE.NAME=VALUE`` per node of ``nodes``; None (message printed) if bad."""
    from slung_bringup.core.scenario import parse_override

    overrides: dict[str, dict] = {node: {} for node in nodes}
    for text in sets:
        key, value = parse_override(text)
        node, _, name = key.partition(".")
        if node not in overrides or not name:
            names = " or ".join(f"{n}.<parameter>" for n in nodes)
            print(f"slung {who}: override '{text}' must name {names}", file=sys.stderr)
            return None
        overrides[node][name] = value
    return overrides


def cluster_study(args: argparse.Namespace, command: str, study) -> int:
    """Run ``study(client, first_domain)`` on the Dask cluster of ``args``; 1 after an error."""
    from slung_tuning.cluster import dask_client

    try:
        with dask_client(args.scheduler, args.workers) as client:
            study(client, args.domain_id or default_domain_id())
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"slung {command}: {exc}", file=sys.stderr)
        return 1
    return 0
