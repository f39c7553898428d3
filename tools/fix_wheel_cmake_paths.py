"""Rewrite the wheel build host's paths that the ROS 2 message wheels hard-code in their CMake files.

About 20 exported ``*.cmake`` files of the ros-jazzy message wheels name
``/opt/python/cp311-cp311/include/python3.11`` and
``/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include``; CMake then refuses
them ("includes non-existent path").  This rewrites them to this venv's Python and numpy include
directories.  Idempotent; rerun after reinstalling message wheels (./rths setup does).

usage: python tools/fix_wheel_cmake_paths.py VENV
"""

from __future__ import annotations

import pathlib
import sys
import sysconfig

import numpy

BUILD_HOST_NUMPY = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"
BUILD_HOST_PYTHON = "/opt/python/cp311-cp311/include/python3.11"


def main(argv: list[str]) -> int:
    venv = pathlib.Path(argv[1] if len(argv) > 1 else sys.prefix)
    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    for need in (py_inc, np_inc):
        if not pathlib.Path(need).is_dir():
            print(f"include directory {need} does not exist", file=sys.stderr)
            return 1
    changed = 0
    for path in venv.rglob("*.cmake"):
        text = path.read_text(errors="surrogateescape")
        if "/opt/python/cp311-cp311" not in text:
            continue
        new = text.replace(BUILD_HOST_NUMPY, np_inc).replace(BUILD_HOST_PYTHON, py_inc)
        if new != text:
            path.write_text(new, errors="surrogateescape")
            changed += 1
    leftover = [p for p in venv.rglob("*.cmake") if "/opt/python/cp311-cp311" in p.read_text(errors="ignore")]
    print(f"rewrote {changed} CMake files (python {py_inc}, numpy {np_inc})")
    if leftover:
        print("still naming the build host:", *map(str, leftover), sep="\n  ", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
