#!/usr/bin/env python3
"""Repair the CMake exports of the ROS 2 PyPI wheels (docs/setup.md).

The wheels' exported CMake targets name the Python include directory and the numpy include
directory of the machine that built them (``/opt/python/cpXY-cpXY/...``). CMake refuses a
target whose INTERFACE_INCLUDE_DIRECTORIES does not exist, so ``rosidl_generate_interfaces``
fails at generate time. This rewrites those paths, in place, to this interpreter's.
Idempotent: a second run finds nothing to change.
"""

from __future__ import annotations

import pathlib
import re
import sys
import sysconfig

import numpy

_BUILD_MACHINE_NUMPY = re.compile(
    r"/opt/python/cp\d+-cp\d+/lib/python\d+\.\d+/site-packages/numpy/_core/include"
)
_BUILD_MACHINE_PYTHON = re.compile(r"/opt/python/cp\d+-cp\d+/include/python\d+\.\d+")


def repair(prefix: pathlib.Path) -> int:
    """Rewrite every ``*.cmake`` under ``prefix/share``; return how many files changed."""
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = 0
    for cmake_file in (prefix / "share").rglob("*.cmake"):
        text = cmake_file.read_text(encoding="utf-8", errors="surrogateescape")
        fixed = _BUILD_MACHINE_NUMPY.sub(numpy_include, text)
        fixed = _BUILD_MACHINE_PYTHON.sub(python_include, fixed)
        if fixed != text:
            cmake_file.write_text(fixed, encoding="utf-8", errors="surrogateescape")
            changed += 1
    return changed


if __name__ == "__main__":
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else sys.prefix)
    print(f"fix_wheel_cmake: repaired {repair(root)} CMake files under {root}/share")
