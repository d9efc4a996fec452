"""The colcon workspace build of src/ and msg_defs/ that tests/system/test_install_tree.py tests.

Its build base is the workspace's own, ``build/test_install_tree/`` of the repository (git
ignores build/, ``make clean`` removes it), as a developer's colcon workspace keeps one: on a
fresh clone the build is clean (edt_interfaces' rosidl generation and compilation: 44 s on one
core, see :func:`colcon`), and after that it is colcon's incremental build into a new install
base (6 s; ``--cmake-force-configure``: without it colcon keeps the first run's install
prefix and installs edt_interfaces nowhere new). A file lock keeps two builds of one tree
from building into it at once; a tree without a writable build/ builds in ``fallback``.

Run as a script (``make test`` does, at nice 19 beside its realtime tests, whose one busy core
leaves the other idle), it makes that clean build ahead of the test, which then builds
incrementally: ``python tests/system/colcon_workspace.py``. Its install base is
``build/test_install_tree_prebuild/``; the test still builds and installs into its own.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
VENV = Path(sys.prefix)
BUILD_TIMEOUT_S = 600.0
#: Variables of the test process that must not leak into a freshly sourced workspace shell.
_NOT_INHERITED = ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH", "PYTHONPATH", "COLCON_PREFIX_PATH",
                  "CMAKE_PREFIX_PATH", "AMENT_PREFIX_PATH")


def underlay_env(base: dict[str, str]) -> dict[str, str]:
    """``base`` as a shell that sourced only the underlay: the venv's ROS wheels."""
    env = {key: value for key, value in base.items() if key not in _NOT_INHERITED}
    env.update(AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV),
               PATH=f"{VENV / 'bin'}{os.pathsep}{base.get('PATH', '/usr/bin:/bin')}")
    return env


@contextlib.contextmanager
def build_base(fallback: Path) -> Iterator[Path]:
    """The workspace's build base ``build/test_install_tree`` (``fallback`` if it cannot be
    created), held under an exclusive file lock."""
    base = REPO / "build" / "test_install_tree"
    try:
        base.mkdir(parents=True, exist_ok=True)
        lock = open(base.with_suffix(".lock"), "a")  # noqa: SIM115
    except OSError:
        yield fallback
        return
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield base


def colcon(args: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    """``colcon ARGS`` of the venv with ``env`` on one core; fails the test on a non-zero exit.

    One core, as every test of a pytest-xdist worker: colcon's CMake builds run ``make
    -j<cores>`` unless MAKEFLAGS says otherwise, which took ~1.5 cores here and starved the
    other worker's test (a fresh clone's CI: the supervision test's launcher fell so far
    behind its loop that the scheduled kill came after the last step). This colcon has no
    parallel executor: it builds one package at a time.
    """
    env = {**env, "MAKEFLAGS": "-j1", "CMAKE_BUILD_PARALLEL_LEVEL": "1"}
    verb = args[2] if args[0] == "--log-base" else args[0]
    started = time.monotonic()
    result = subprocess.run([str(VENV / "bin" / "colcon"), *args], cwd=cwd, env=env, capture_output=True,
                            text=True, timeout=BUILD_TIMEOUT_S)
    print(f"colcon {verb}: {time.monotonic() - started:.1f} s")
    assert result.returncode == 0, f"colcon {args} failed:\n{result.stdout[-6000:]}\n{result.stderr[-3000:]}"
    return result


def build_workspace(out: Path) -> Path:
    """``colcon build`` of src/ and msg_defs/ in the workspace's build base, into the install
    base ``out/install`` (log base ``out/log``); returns the install base."""
    with build_base(out / "build") as build:
        result = colcon(["--log-base", str(out / "log"), "build",
                         "--base-paths", str(REPO / "src"), str(REPO / "msg_defs"),
                         "--build-base", str(build), "--install-base", str(out / "install"),
                         "--cmake-force-configure",
                         "--cmake-args", "-DBUILD_TESTING=OFF", f"-DPython3_EXECUTABLE={sys.executable}"],
                        out, underlay_env(dict(os.environ)))
    for package in ("edt_interfaces", "edt_tether"):
        assert f"Finished <<< {package}" in result.stdout, result.stdout[-2000:]
    return out / "install"


if __name__ == "__main__":
    prebuild = REPO / "build" / "test_install_tree_prebuild"
    prebuild.mkdir(parents=True, exist_ok=True)
    build_workspace(prebuild)
