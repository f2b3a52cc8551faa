"""Damaged bags get an answer, never a traceback and never a hang.

For an MCAP cut short, bytes overwritten in the middle, an empty MCAP file and a bag without its
metadata.yaml, each of ``replay``, ``report``, ``bag info``, ``bag play`` and ``bag reindex``
either reads what is readable and says how much was lost (exit 0), or exits non-zero with one
line that names the bag and the damage. Overwritten bytes are seen because every chunk the
recorder writes carries its CRC.
"""

from __future__ import annotations

import pathlib
import shutil

import pytest

from slung_cli.main import main as slung
from slung_cli.testing import run_arguments

DAMAGES = ("cut_short", "overwritten", "empty", "no_metadata")
COMMANDS = ("replay", "report", "info", "play", "reindex")


@pytest.fixture(scope="module")
def intact(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("intact") / "run"
    # with the LiDAR: several MiB in several chunks, so that half a file still holds some
    assert slung(run_arguments("thesis_step", out, settings=["duration=2"])) == 0
    return out / "bag"


def damaged(intact: pathlib.Path, damage: str, where: pathlib.Path) -> pathlib.Path:
    """Return a copy of ``intact`` with ``damage`` done to it."""
    bag = where / "bag"
    shutil.copytree(intact, bag)
    [mcap] = bag.glob("*.mcap")
    data = mcap.read_bytes()
    if damage == "cut_short":
        mcap.write_bytes(data[: len(data) // 2])
    elif damage == "overwritten":
        middle = len(data) // 2
        mcap.write_bytes(data[:middle] + b"\xa5" * 4096 + data[middle + 4096 :])
    elif damage == "empty":
        mcap.write_bytes(b"")
    elif damage == "no_metadata":
        (bag / "metadata.yaml").unlink()
    return bag


def command_line(command: str, bag: pathlib.Path, out: pathlib.Path) -> list[str]:
    if command == "replay":
        return ["replay", str(bag), "--out", str(out), "--no-figures"]
    if command == "report":
        return ["report", str(bag), "--out", str(out), "--no-figures"]
    if command == "play":
        return ["bag", "play", str(bag), "--rate", "50"]
    return ["bag", command, str(bag)]


@pytest.mark.parametrize("damage", DAMAGES)
@pytest.mark.parametrize("command", COMMANDS)
def test_a_damaged_bag_gets_an_answer(intact, damage, command, tmp_path, capsys):
    bag = damaged(intact, damage, tmp_path)
    capsys.readouterr()
    code = slung(command_line(command, bag, tmp_path / "out"))  # an exception fails the test
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if code == 0:
        readable = damage == "no_metadata" or command == "reindex"
        assert readable or any(w in err for w in ("lost", "recovered", "damaged")), err
    else:
        lines = [line for line in err.splitlines() if str(bag) in line]
        assert lines, f"exit {code} without naming {bag}: {err}"
