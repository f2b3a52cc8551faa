"""A newcomer's first hour: the docs' commands, and the mistakes a newcomer makes.

Every ``./slung ...`` command line the README and ``docs/`` show parses (a docs command that the
CLI no longer takes fails here); a short walk through the commands of the first hour runs for
real (exit codes, no traceback, the answers); and each mistake is refused before anything starts,
with exit 2, a message that names it, and nothing written.
"""

from __future__ import annotations

import json
import pathlib
import re
import shlex

import pytest

from slung_cli import parser as cli_parser
from slung_cli.main import main as slung

ROOT = pathlib.Path(__file__).resolve().parents[3]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: A synopsis, not a command: optional parts, alternatives, placeholders.
SYNOPSIS = re.compile(r"\[|\||\.\.\.|\b[A-Z][A-Z_]{2,}\b")


def docs_commands() -> list[tuple[str, str]]:
    """Return (document, command) of every complete ``./slung`` command line in the docs.

    Inline code may break a command across lines; a code block holds one a line. A bare
    subcommand's name (``./slung tune-ekf`` in a sentence) names it, it is no command line.
    """
    found = []
    for doc in DOCS:
        text = doc.read_text()
        spans = re.findall(r"`\./slung ([^`]+)`", text)
        lines = re.findall(r"^\s*\./slung (.+)$", text, flags=re.M)
        for command in (*spans, *lines):
            command = " ".join(command.split("#")[0].split())
            if len(command.split()) > 1 and not SYNOPSIS.search(command):
                if not command.endswith("--out"):
                    found.append((doc.name, command))
    return sorted(set(found))


def test_the_docs_show_commands():
    assert len(docs_commands()) > 30  # the walk below reads what the docs say


@pytest.mark.parametrize("doc, command", docs_commands())
def test_every_command_the_docs_show_parses(doc, command, monkeypatch):
    """What the docs tell a newcomer to type is a command line ``slung`` takes."""
    monkeypatch.setattr(cli_parser, "existing_bag", str)  # the bags are the walk's business
    try:
        cli_parser.build_parser().parse_args(shlex.split(command))
    except SystemExit as exc:
        pytest.fail(f"{doc}: `./slung {command}` is refused (exit {exc.code})")


def answer(capfd, argv: list[str]) -> tuple[int, str]:
    """Return the exit code of ``slung ARGV`` and what it and its children printed."""
    capfd.readouterr()
    code = slung(argv)
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err
    return code, out + err


@pytest.fixture(scope="module")
def walk(tmp_path_factory) -> pathlib.Path:
    """Return the folder of a short run as the README's first steps fly it (``--out bags/fo``)."""
    where = tmp_path_factory.mktemp("first-hour")
    argv = ["run", "thesis_step", "--set", "controller.mode=fo", "--set", "seed=3"]
    argv += ["--set", "duration=3", "--no-animation", "--out", str(where / "fo")]
    assert slung(argv) == 0
    return where


def test_a_run_starts_without_a_warning_and_prints_figures_that_fit(walk, capfd):
    code, text = answer(
        capfd,
        ["run", "thesis_step", "--set", "duration=2", "--no-animation", "--out", str(walk / "q")],
    )
    assert code == 0
    assert "WARN" not in text and "failsafe" not in text  # the start's failsafe is normal
    own = "\n".join(line for line in text.splitlines() if not line.startswith("["))  # not logs
    assert "None" not in own and "nan" not in own
    assert not re.search(r"\d\.\d{5,}", own)  # figures rounded to what they mean


def test_every_bag_command_takes_the_runs_folder(walk, capfd):
    run = str(walk / "fo")
    assert answer(capfd, ["bag", "info", run])[0] == 0
    code, text = answer(capfd, ["report", run, "--out", str(walk / "fo-report"), "--no-animation"])
    assert code == 0
    assert f"bag {walk / 'fo' / 'bag'}" in text  # the path printed is where the bag is
    assert (walk / "fo-report" / "report.md").exists()


def test_report_never_replaces_a_runs_summary_without_force(walk, capfd):
    before = (walk / "fo" / "summary.json").read_bytes()
    code, text = answer(capfd, ["report", str(walk / "fo"), "--no-animation"])
    assert code == 2 and "--force" in text
    assert (walk / "fo" / "summary.json").read_bytes() == before


def test_a_replay_keeps_the_identity_of_the_run(walk, capfd):
    out = walk / "fo-replay"
    code, text = answer(capfd, ["replay", str(walk / "fo"), "--out", str(out), "--no-animation"])
    assert code == 0 and "nan" not in text
    report = (out / "report.md").read_text()
    assert report.startswith("# thesis_step — controller FO")
    assert "seed 3" in report


@pytest.mark.parametrize(
    "argv, said",
    [
        (["run", "thesis_step", "--set", "trajectory.shaper=zvdd"], "did you mean 'zvd'"),
        (["run", "thesis_step", "--set", "trajectory.shaper_model=foo"], "one of held, free"),
        (["run", "thesis_step", "--set", "seed=1.5"], "'seed' must be an integer"),
        (["run", "thesis_step", "--set", "controller.mdoe=fo"], "did you mean 'mode'"),
        (["run", "/nonexistent/x.yaml"], "no such scenario file: /nonexistent/x.yaml"),
        (["run", "thesis_stp"], "did you mean 'thesis_step'"),
        (["survey", "plan", "--rect", "0,0,6", "--out", "x.yaml"], "e.g. 0,0,6,2"),
        (["report", "/nonexistent/run"], "no such bag: /nonexistent/run"),
        (["replay", "/nonexistent/run"], "no such bag: /nonexistent/run"),
        (["bag", "info", "/nonexistent/run"], "no such bag: /nonexistent/run"),
        (["bag", "play", "/nonexistent/run"], "no such bag: /nonexistent/run"),
        (["bag", "reindex", "/nonexistent/run"], "no such bag: /nonexistent/run"),
    ],
)
def test_a_mistake_is_refused_before_anything_starts(argv, said, tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, text = answer(capfd, [*argv, *(["--out", "out"] if argv[0] == "run" else [])])
    assert code == 2 and said in text, text
    assert "recording into" not in text and not (tmp_path / "out").exists()


def test_an_export_needs_the_datums_altitude(walk, capfd):
    argv = ["survey", "export", str(walk / "fo"), "--datum", "46.5,6.5", "--out", "t"]
    code, text = answer(capfd, argv)
    assert code == 2 and "LAT,LON,ALT" in text and "46.5197,6.5657,422.3" in text


def test_one_word_flies_the_lqi_on_thesis_step(walk, capfd):
    argv = ["run", "thesis_step", "--set", "controller.mode=lqi", "--set", "duration=1.5"]
    code, _ = answer(capfd, [*argv, "--no-animation", "--out", str(walk / "lqi")])
    assert code == 0


def test_every_help_shows_its_defaults(capfd):
    for argv in (["survey", "plan"], ["sweep"], ["approx"], ["run"]):
        code, text = answer(capfd, [*argv, "--help"])
        assert code == 0 and "(default:" in text, argv


def test_a_datum_in_the_south_and_west_is_a_value_not_an_option(walk):
    """``--datum -33.87,151.21,58``: argparse alone takes the leading minus for an option."""
    args = cli_parser.build_parser().parse_args(
        ["survey", "export", str(walk / "fo"), "--datum", "-33.87,-151.21,58", "--out", "t"]
    )
    assert args.datum == "-33.87,-151.21,58"


def test_one_word_flies_outdoors_on_gnss_and_the_ekf(walk, capfd):
    """``sensing=outdoor``: no motion capture in the bag; the fixes and the EKF's odometry."""
    from slung_bringup.core.bagio import bag_topics, read_bag

    out = walk / "outdoor"
    argv = ["run", "thesis_step", "--set", "sensing=outdoor", "--set", "duration=4"]
    argv += ["--set", "plant.gnss_episodes=['float 1.0 2.0', 'none 2.5 4.0']"]
    code, text = answer(capfd, [*argv, "--no-animation", "--out", str(out)])
    assert code == 0, text
    assert "failsafe at" not in text  # a 1.5 s outage: the drone flies on the EKF's estimate
    topics = bag_topics(out / "bag")
    assert topics["/slung/gnss/fix"] == "sensor_msgs/msg/NavSatFix"
    assert topics["/slung/odometry"] == "nav_msgs/msg/Odometry"
    assert not list(read_bag(out / "bag", ["/slung/mocap/pose"]))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["missed_steps"] == 0
    # RTK fixes of about 1 cm (2 cm vertical): the EKF's drone within a few cm of the truth
    assert max(summary["estimation"]["drone_rms_m"].values()) < 0.04

    # the exported traces carry the fix quality of their time: RTK float 5 in its episode, else 4
    argv = ["survey", "export", str(out), "--datum", "-33.87,151.21,58", "--all"]
    code, text = answer(capfd, [*argv, "--format", "dzg", "--out", str(walk / "traces")])
    assert code == 0, text
    (dzg,) = (walk / "traces").glob("*.DZG")
    ticks = [int(line.split(",")[2]) for line in dzg.read_text().splitlines() if "GSSIS" in line]
    qualities = [int(line.split(",")[6]) for line in dzg.read_text().splitlines() if "GGA" in line]
    by_time = dict(zip(ticks, qualities))
    assert {q for t, q in by_time.items() if 1100 <= t < 2000} == {5}
    assert {q for t, q in by_time.items() if 2100 <= t < 2500 or 100 <= t < 1000} == {4}
    assert {q for t, q in by_time.items() if t >= 3600} == {6}  # no fix for over a second
