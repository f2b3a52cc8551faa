"""Every slung executable resolves through the ament index as `ros2 run` does, starts and stops."""

from __future__ import annotations

import os
import signal
import subprocess
import time

from ament_index_python.packages import get_packages_with_prefixes
import pytest

from slung_ros import domains
from slung_ros.executors import resolve_executable

#: The executables of docs/architecture.md.
EXPECTED = [
    ("slung_sim", "plant"),
    ("slung_control", "controller"),
    ("slung_control", "mixer"),
    ("slung_control", "trajectory"),
    ("slung_bringup", "recorder"),
    ("slung_cli", "slung"),
    ("slung_lidar", "vlp16"),
    ("slung_lidar", "tracker"),
    ("slung_estimation", "ekf"),
    ("slung_bringup", "player"),
    ("slung_bringup", "container"),
]
NOT_NODES = {
    "slung",
    "player",
    "container",
}  # the CLI, the player (needs a bag), the container (needs nodes): checked by their own tests


def installed_executables():
    found = []
    for package, prefix in sorted(get_packages_with_prefixes().items()):
        lib = os.path.join(prefix, "lib", package)
        if package.startswith("slung_") and os.path.isdir(lib):
            found += [
                (package, name)
                for name in sorted(os.listdir(lib))
                if os.access(os.path.join(lib, name), os.X_OK)
            ]
    return found


def test_expected_executables_are_installed():
    assert set(EXPECTED) <= set(installed_executables())


def test_resolution_fails_clearly_for_unknown_names():
    with pytest.raises(LookupError, match="no_such_pkg"):
        resolve_executable("no_such_pkg", "plant")
    with pytest.raises(LookupError, match="no_such_exe"):
        resolve_executable("slung_sim", "no_such_exe")


def _start(package, executable, *ros_args, args=()):
    domain = domains.domain_at(os.getpid() + 50)  # away from the in-process harness's picks
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    cmd = [resolve_executable(package, executable), *args, "--ros-args", *ros_args]
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )


@pytest.mark.parametrize(
    "package, executable", [e for e in installed_executables() if e[1] not in NOT_NODES]
)
def test_executable_starts_and_stops_on_sigint(package, executable, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the recorder writes its default bag under the working directory
    proc = _start(package, executable)
    seen = _wait_for_line(
        proc, "ready", timeout=60.0
    )  # a cold start imports scipy: can take seconds
    assert proc.poll() is None, "".join(seen)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=15)
    assert proc.returncode == 0, "".join(seen) + out
    assert any("ready" in line for line in seen)


def _wait_for_line(proc, text: str, timeout: float) -> list[str]:
    """Return ``proc``'s output lines up to the first containing ``text`` (or timeout, exit)."""
    import selectors

    lines: list[str] = []
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        if sel.select(timeout=0.2):
            line = proc.stdout.readline()
            lines.append(line)
            if text in line:
                break
    return lines


def test_params_file_is_read(tmp_path):
    params = tmp_path / "plant.yaml"
    params.write_text("plant:\n  ros__parameters:\n    cable_length: 1.5\n    fixed_drone: true\n")
    proc = _start("slung_sim", "plant", "--params-file", str(params))
    seen = "".join(_wait_for_line(proc, "ready", timeout=60.0))
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=15)
    assert "L=1.5 m" in seen + out and "fixed drone" in seen + out


def test_container_composes_nodes_each_with_its_params_file_section(tmp_path):
    params = tmp_path / "container.yaml"
    params.write_text(
        "tracker:\n  ros__parameters:\n    cable_length: 1.7\n"
        f"recorder:\n  ros__parameters:\n    output: {tmp_path / 'bag'}\n"
    )
    proc = _start(
        "slung_bringup", "container", "--params-file", str(params), args=["tracker", "recorder"]
    )
    seen = _wait_for_line(proc, "recorder ready", timeout=60.0)
    assert proc.poll() is None, "".join(seen)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=15)
    text = "".join(seen) + out
    assert proc.returncode == 0, text
    assert "tracker ready: L=1.7 m" in text and "bag closed" in text
    assert (tmp_path / "bag" / "metadata.yaml").exists()


def test_container_refuses_an_unknown_node_name():
    proc = _start("slung_bringup", "container", args=["tracker", "no_such_node"])
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 2 and "no_such_node" in out


@pytest.mark.parametrize("name, value", [("cable_length", "-1.0"), ("payload_mass", "-0.5")])
def test_out_of_range_parameter_exits_with_a_message_naming_it(name, value):
    proc = _start("slung_sim", "plant", "-p", f"{name}:={value}")
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 2
    assert f"parameter '{name}'" in out


def test_the_cli_answers_help_on_every_subcommand():
    for args in (
        [],
        ["run"],
        ["report"],
        ["replay"],
        ["sweep"],
        ["bag", "info"],
        ["bag", "play"],
        ["approx"],
    ):
        result = subprocess.run(
            [resolve_executable("slung_cli", "slung"), *args, "--help"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert result.returncode == 0 and "usage: slung" in result.stdout


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_end_a_node_as_sigint_does(sig, tmp_path):
    bag = tmp_path / "bag"
    proc = _start("slung_bringup", "recorder", "-p", f"output:={bag}")
    seen = _wait_for_line(proc, "ready", timeout=60.0)
    assert proc.poll() is None, "".join(seen)
    proc.send_signal(sig)
    out, _ = proc.communicate(timeout=15)
    assert proc.returncode == 0, "".join(seen) + out
    assert "bag closed" in out  # destroy_node ran: the bag is finished
    assert (bag / "metadata.yaml").exists()


def test_the_plant_alone_exits_with_0_at_its_duration():
    proc = _start(
        "slung_sim",
        "plant",
        "-p",
        "lockstep:=false",
        "-p",
        "duration:=0.5",
        "-p",
        "real_time_factor:=2.0",
        "-p",
        "fixed_drone:=true",
    )
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    assert "reached duration 0.5 s" in out


def test_keep_alive_keeps_the_plant_up_after_its_duration():
    proc = _start(
        "slung_sim",
        "plant",
        "-p",
        "lockstep:=false",
        "-p",
        "duration:=0.2",
        "-p",
        "keep_alive:=true",
        "-p",
        "fixed_drone:=true",
    )
    seen = "".join(_wait_for_line(proc, "reached duration", timeout=60.0))
    time.sleep(1.0)
    assert proc.poll() is None, seen  # still up a second after its duration
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=15)
    assert proc.returncode == 0, seen + out
