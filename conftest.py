"""What every package's tests share: under pytest-xdist, each worker its own ROS domains.

``make test`` runs the suite on a worker per core (``-n``). Each worker gets a disjoint span of
domain ids (``slung_ros.domains``) for the graphs and harnesses its tests start, so two tests
running at once never hear each other's nodes.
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
