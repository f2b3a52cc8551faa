"""How a run ends and what it leaves: signals end it cleanly, nothing is overwritten by surprise.

Facts checked: SIGTERM and SIGHUP end ``slung run`` (composed and isolated) as Ctrl-C does — a
finished bag, a summary saying ``interrupted``, exit code 128 + the signal, no child process
left; a refused run leaves an earlier run byte for byte; ``--force`` replaces it.
"""

from __future__ import annotations

import hashlib
import json
import pathlib
import signal
import subprocess

import pytest

from slung_bringup.core.bagio import read_bag
from slung_cli.main import main as slung
from slung_cli.testing import (
    WITHOUT_SENSING,
    children_of,
    run_arguments,
    start_run,
    wait_until_recording,
)

FAST = WITHOUT_SENSING


def alive(pid: int) -> bool:
    try:
        stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def start(out: pathlib.Path, *extra: str) -> subprocess.Popen:
    return start_run(out, "thesis_step", "--set", "duration=60", *FAST, "--no-figures", *extra)


@pytest.mark.parametrize(
    "isolated, sig", [(False, signal.SIGTERM), (True, signal.SIGHUP), (True, signal.SIGTERM)]
)
def test_a_signal_ends_the_run_cleanly(tmp_path, isolated, sig):
    out = tmp_path / "run"
    proc = start(out, *(["--isolated"] if isolated else []))
    wait_until_recording(out, proc)
    descendants = children_of(proc.pid)
    if isolated:
        descendants += [c for p in list(descendants) for c in children_of(p)]
        assert len(descendants) >= 4  # recorder, controller, mixer, trajectory, plant
    proc.send_signal(sig)
    output, _ = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["status"] == "interrupted", summary
    assert 0.5 < summary["sim_time_s"] < 60.0
    stamps = [
        m.msg.header.stamp.sec + m.msg.header.stamp.nanosec * 1e-9
        for m in read_bag(out / "bag", ["/slung/state"])
    ]
    stopped_at = float(summary["status_detail"].rsplit("t=", 1)[1].split()[0])
    assert abs(stopped_at - stamps[-1]) < 0.015  # the bag holds the run up to the plant's stop
    assert len(stamps) > 0.9 * 100 * summary["sim_time_s"]  # at 100 Hz, nothing lost midway
    assert not [pid for pid in descendants if alive(pid)]
    assert not list(tmp_path.glob(".run.staging-*"))


def fingerprint(directory: pathlib.Path) -> dict[str, str]:
    return {
        str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(directory.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def earlier_run(tmp_path):
    out = tmp_path / "run"
    assert slung(run_arguments("thesis_step", out, *FAST, settings=["duration=0.5"])) == 0
    (out / "notes.txt").write_text("mine, not the run's\n")
    return out


def test_a_refused_run_leaves_the_earlier_one_byte_for_byte(earlier_run, capsys):
    before = fingerprint(earlier_run)
    typo = [
        "run",
        "thesis_step",
        "--set",
        "controller.mdoe=fo",
        "--out",
        str(earlier_run),
        "--force",
    ]
    assert slung(typo) == 2
    assert "mdoe" in capsys.readouterr().err
    assert (
        slung(run_arguments("thesis_step", earlier_run, *FAST, settings=["duration=0.5"])) == 2
    )  # holds a run, no --force
    assert "--force" in capsys.readouterr().err
    assert fingerprint(earlier_run) == before
    assert not list(earlier_run.parent.glob(".run.staging-*"))


def test_force_replaces_the_run_and_keeps_other_files(earlier_run):
    (earlier_run / "stale.png").write_bytes(b"an old figure")
    assert (
        slung(
            [
                "run",
                "thesis_step",
                "--set",
                "duration=0.7",
                *FAST,
                "--out",
                str(earlier_run),
                "--force",
            ]
        )
        == 0
    )
    summary = json.loads((earlier_run / "summary.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(0.7) and summary["status"] == "completed"
    assert summary["bag"] == str(earlier_run / "bag")
    assert not (earlier_run / "stale.png").exists()
    assert (earlier_run / "notes.txt").read_text() == "mine, not the run's\n"


def test_reindex_recovers_a_bag_whose_run_was_killed_with_sigkill(tmp_path):
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    from slung_bringup.core.configuration import bag_configuration

    out = tmp_path / "run"
    proc = start(out)
    wait_until_recording(out, proc, 4_000_000)  # a few seconds of data
    proc.kill()  # SIGKILL: no handler runs, the MCAP has no summary and no footer
    output, _ = proc.communicate()
    (staging,) = tmp_path.glob(".run.staging-*")
    assert f"recording into {staging}" in output  # the run said where its data goes
    bag = staging / "bag"
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(Exception):  # noqa: B017 - whatever rosbags raises, it cannot read it
        Reader(bag).open()
    assert slung(["bag", "reindex", str(bag)]) == 0
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert reader.message_count == sum(counts.values()) > 1000
    assert counts["/slung/parameters"] == 1
    assert bag_configuration(bag)["scenario"]["name"] == "thesis_step"
    with open(next(bag.glob("*.mcap")), "rb") as f:  # a complete MCAP for mcap's reader too
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == sum(counts.values())
    states = [m.msg for m in read_bag(bag, ["/slung/state"])]
    assert len(states) == counts["/slung/state"] and states[-1].header.stamp.sec >= 1


def test_a_run_killed_hard_is_named_by_the_next_run_and_recovered_into_its_out(tmp_path, capsys):
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    out = tmp_path / "run"
    proc = start(out)
    wait_until_recording(out, proc, 4_000_000)  # a few seconds of data
    proc.kill()
    proc.wait()
    (leftover,) = tmp_path.glob(".run.staging-*")
    assert not out.exists() or not any(out.iterdir())  # --out is empty: the data is hidden
    capsys.readouterr()
    assert slung(run_arguments("thesis_step", out, *FAST, settings=["duration=0.2"])) == 0
    assert f"{leftover} holds a run into {out}" in capsys.readouterr().err
    assert slung(["bag", "recover", str(out), "--no-figures"]) == 2  # it holds the new run
    assert slung(["bag", "recover", str(out), "--force", "--no-figures"]) == 0
    assert not leftover.exists()
    bag = out / "bag"
    with Reader(bag) as reader:  # rosbags reads all of it
        counts = {c.topic: c.msgcount for c in reader.connections}
        read = sum(1 for _ in reader.messages())
    assert read == sum(counts.values()) > 1000
    with open(next(bag.glob("*.mcap")), "rb") as f:  # and so does mcap's own reader
        reader = make_reader(f)
        assert sum(1 for _ in reader.iter_messages()) == read
    result = json.loads((out / "summary.json").read_text())
    assert result["status"] == "interrupted" and result["interrupted"] is True
    assert result["scenario"] == "thesis_step" and result["sim_time_s"] >= 1.0
    assert (out / "report.md").exists()
    assert slung(["bag", "recover", str(out)]) == 2  # nothing is left to recover
