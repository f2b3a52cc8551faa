"""``slung bag recover DIR``: the run a hard kill left in its staging directory, made whole.

A run killed outright (``kill -9``, an out-of-memory kill, a power cut) cannot move its bag into
``--out``: it stays in the hidden staging directory beside it (``outputs.RunDirectory``). This
finds the newest such leftover of ``DIR``, rebuilds its bag (``bagio.reindex``: a complete MCAP
and ``metadata.yaml`` with everything up to the last complete record, and the run's
configuration), marks it ``interrupted``, writes its summary and report, and moves it into
``DIR``.
"""

from __future__ import annotations

from dataclasses import dataclass
import pathlib

from slung_bringup.core.bagio import annotate_bag
from slung_bringup.core.configuration import bag_configuration
from slung_bringup.core.reindex import Reindexed, reindex
from slung_bringup.core.topics import CUSTOM_DATA_KEY, PARAMETERS_TOPIC
from slung_bringup.outputs import RunDirectory


class RecoverError(RuntimeError):
    """Nothing to recover, or nowhere to put it; the message says which."""


@dataclass(frozen=True)
class Recovered:
    """What ``recover`` did: the staging directory it took, the messages kept, the others left."""

    staging: pathlib.Path
    messages: Reindexed
    others: list[pathlib.Path]


def recover(directory: pathlib.Path, force: bool = False) -> tuple[Recovered, pathlib.Path]:
    """Rebuild the newest leftover run of ``directory``; return it and its staged copy.

    The caller writes the summary into the staged copy and moves it in
    (``RunDirectory.replace_with``). Raises ``RecoverError`` when there is no leftover, when it
    holds no bag, or when ``directory`` holds a run already and ``force`` is not given.
    """
    target = RunDirectory(directory)
    leftovers = target.leftovers()
    if not leftovers:
        raise RecoverError(
            f"no leftover run of {directory} (no {target.path.parent}/.{target.path.name}"
            ".staging-* of a process that is gone)"
        )
    staging, others = leftovers[0], leftovers[1:]
    bag = staging / "bag"
    if not bag.is_dir():
        raise RecoverError(f"{staging} holds no bag: the run was killed before it recorded")
    if target.holds_run() and not force:
        raise RecoverError(f"{directory} holds a run already; pass --force to replace it")
    counts = reindex(bag, CUSTOM_DATA_KEY, PARAMETERS_TOPIC)
    configuration = bag_configuration(bag) or {}
    scenario = configuration.get("scenario", {})
    controller = configuration.get("nodes", {}).get("controller", {})
    annotate_bag(
        bag,
        {
            "scenario": scenario.get("name", ""),
            "controller": controller.get("mode", ""),
            "seed": scenario.get("seed", ""),
            "bag": str(target.path / "bag"),
            "interrupted": "true",
            "status": "interrupted",
            "status_detail": "killed before it ended; recovered by slung bag recover "
            f"({counts.recovered} messages up to the last complete record)",
        },
    )
    return Recovered(staging, counts, others), staging
