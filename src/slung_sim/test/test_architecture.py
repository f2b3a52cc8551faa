"""Core modules of every slung package stay ROS-free (DESIGN.md §2)."""
from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

SLUNG_PACKAGES = ["slung_sim", "slung_lidar", "slung_estimation", "slung_control", "slung_bringup"]


def core_modules():
    names = []
    for package in SLUNG_PACKAGES:
        try:
            core = importlib.import_module(f"{package}.core")
        except ModuleNotFoundError:
            continue
        names += [f"{package}.core.{m.name}" for m in pkgutil.iter_modules(core.__path__)]
    return names


def test_there_is_a_core():
    assert "slung_sim.core.dynamics" in core_modules()


def test_core_modules_never_import_rclpy():
    code = ("import importlib, sys\n"
            f"for name in {core_modules()!r}:\n"
            "    importlib.import_module(name)\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'slung_msgs'))\n"
            "print(bad)\n"
            "sys.exit(1 if bad else 0)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
