"""What every package's tests share: under pytest-xdist, each worker its own ROS domains.

``make test`` runs the suite on a worker per core (``-n``). Each worker gets a disjoint span of
domain ids (``slung_ros.domains``) for the graphs and harnesses its tests start, so two tests
running at once never hear each other's nodes. The heaviest test files are collected first
(``HEAVIEST_FIRST``).
"""

from __future__ import annotations

import os

from slung_ros import domains

_WORKER = os.environ.get("PYTEST_XDIST_WORKER")  # gw0, gw1, ... (set by xdist in its workers)
if _WORKER:
    _INDEX = int(_WORKER.removeprefix("gw"))
    _COUNT = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    _FIRST, _LAST = domains.DEFAULT_SPAN
    _SIZE = (_LAST - _FIRST + 1) // _COUNT
    os.environ[domains.ENVIRONMENT] = (
        f"{_FIRST + _INDEX * _SIZE}-{_FIRST + (_INDEX + 1) * _SIZE - 1}"
    )

#: The test files that take longest (``make test PYTEST_ARGS=--durations=40``), heaviest first.
#: ``make test`` hands files to its workers in collection order (``--no-loadscope-reorder``):
#: these go out first, so that no worker is left running one of them while the other idles.
HEAVIEST_FIRST = (
    "test_replay.py",
    "test_radar.py",
    "test_faults.py",
    "test_graph.py",
    "test_run_lifecycle.py",
    "test_survey.py",
    "test_tune.py",
    "test_payload_graph.py",
    "test_study.py",
    "test_tuner_and_graph.py",
    "test_ground_scenarios.py",
    "test_first_hour.py",
    "test_live.py",
    "test_dask.py",
)


def pytest_collection_modifyitems(items) -> None:
    """Put the heaviest test files first (the others keep their order)."""
    rank = {name: i for i, name in enumerate(HEAVIEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
