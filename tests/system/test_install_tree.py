"""colcon install tree: the repository built as a ROS 2 workspace, a node started as `ros2 run` does.

The module fixture runs a real ``colcon build`` of both packages, once for the whole module,
into a new install base in pytest's temporary directory. It builds against the venv's ROS
wheels, as docs/ros_install.md describes (AMENT_PREFIX_PATH / CMAKE_PREFIX_PATH = the venv
prefix, the workspace's default isolated layout ``install/<package>/``). Its build base is
the workspace's own, ``build/test_install_tree/`` of the repository (git ignores build/, ``make
clean`` removes it), as a developer's colcon workspace keeps one: on a fresh clone (CI) the
build is clean (edt_interfaces' rosidl generation and compilation: 44 s on one core, see
:func:`colcon`), and after that it is colcon's incremental
build into the new install base (6 s; ``--cmake-force-configure``: without it colcon keeps
the first run's install prefix and installs edt_interfaces nowhere new). What a developer's
incremental build can hide (a module deleted from the source still in the build base) a
fresh clone's build, CI's, shows. A file lock keeps two test runs of one tree from
building into it at once; a tree without a writable build/ builds in the temporary directory.

The node is then started the way ``ros2 run edt_tether actuator_node`` starts it: the shell
environment of ``install/setup.sh``, the package prefix found first in AMENT_PREFIX_PATH, the
executable ``<prefix>/lib/edt_tether/actuator_node``, ROS arguments after it. Domain 70.

Two more builds, of edt_tether only (2-8 s each): a copy of ``src/edt_tether`` alone, as a
release builds it, must install its launch files, scenarios and viewer layouts; and ``colcon
test`` must run the unit tests (setup.cfg's testpaths) and ``colcon test-result`` count them.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from system_harness import TAG_VARIABLE, Processes, RosTestBed

REPO = Path(__file__).resolve().parents[2]
VENV = Path(sys.prefix)
PYTHON_DIR = f"python{sys.version_info.major}.{sys.version_info.minor}"
NODES = ("plant_node", "controller_node", "actuator_node")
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


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``colcon build`` of src/ and msg_defs/ into a temporary install and log base."""
    out = tmp_path_factory.mktemp("colcon")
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


#: share/edt_tether/<dir> -> the files of src/edt_tether/<dir> installed there.
SHARED = {"launch": "*.launch.py", "scenarios": "*.yaml", "rviz": "*.rviz", "foxglove": "*.json"}


def assert_shared_files(share: Path, package_source: Path) -> None:
    """The launch files, scenarios and viewer layouts of the package source are installed under share."""
    for directory, pattern in SHARED.items():
        sources = sorted(package_source.glob(f"{directory}/{pattern}"))
        assert sources, f"no {pattern} in {package_source / directory}"
        assert sorted(p.name for p in (share / directory).iterdir()) == [p.name for p in sources]
        for source in sources:
            assert (share / directory / source.name).read_bytes() == source.read_bytes(), source.name
    names = {p.name for p in (share / "scenarios").iterdir()}
    assert {"fig8.yaml", "fig8_controller_restart.yaml"} <= names
    assert (share / "launch" / "edt_system.launch.py").is_file()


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


def sourced_env(install: Path, base: dict[str, str]) -> dict[str, str]:
    """The environment after ``. install/setup.sh`` in a shell whose underlay is the venv."""
    result = subprocess.run(["sh", "-c", '. "$0/setup.sh" && env -0', str(install)], env=underlay_env(base),
                            capture_output=True, check=True, timeout=60)
    pairs = (item.split("=", 1) for item in result.stdout.decode().split("\0") if "=" in item)
    return dict(pairs)


def package_prefix(env: dict[str, str], package: str) -> Path:
    """The first AMENT_PREFIX_PATH entry holding ``package`` (what ``ros2 run`` looks up)."""
    for prefix in env["AMENT_PREFIX_PATH"].split(os.pathsep):
        if (Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / package).is_file():
            return Path(prefix)
    raise AssertionError(f"{package} is in no prefix of {env['AMENT_PREFIX_PATH']}")


def test_install_tree_layout(workspace: Path) -> None:
    tether = workspace / "edt_tether"
    interfaces = workspace / "edt_interfaces"
    for node in NODES:
        executable = tether / "lib" / "edt_tether" / node
        assert os.access(executable, os.X_OK), executable
        shebang = executable.read_text().splitlines()[0]
        assert Path(shebang.removeprefix("#!")).resolve() == Path(sys.executable).resolve()
    for prefix, package in ((tether, "edt_tether"), (interfaces, "edt_interfaces")):
        assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file()
        assert (prefix / "share" / package / "package.xml").read_bytes() == (
            REPO / ("src" if package == "edt_tether" else "msg_defs") / package / "package.xml").read_bytes()
    source_config = REPO / "src" / "edt_tether" / "edt_tether" / "config"
    assert sorted(p.name for p in (tether / "share" / "edt_tether" / "config").iterdir()) == [
        "actuator.yaml", "controller.yaml", "inject.yaml", "plant.yaml"]
    for path in (tether / "share" / "edt_tether" / "config").iterdir():
        assert path.read_bytes() == (source_config / path.name).read_bytes()
    assert_shared_files(tether / "share" / "edt_tether", REPO / "src" / "edt_tether")
    site = tether / "lib" / PYTHON_DIR / "site-packages" / "edt_tether"
    for module in ("cli.py", "nodes/actuator_node.py", "tools/record.py", "config/actuator.yaml"):
        assert (site / module).is_file(), module

    index = interfaces / "share" / "ament_index" / "resource_index"
    listed = (index / "rosidl_interfaces" / "edt_interfaces").read_text().split()
    for name in ("TetherState", "ResistanceCommand", "ActuatorState"):
        assert f"msg/{name}.msg" in listed
        assert (interfaces / "share" / "edt_interfaces" / "msg" / f"{name}.msg").read_bytes() == (
            REPO / "msg_defs" / "edt_interfaces" / "msg" / f"{name}.msg").read_bytes()
    assert "action/Maneuver.action" in listed
    assert (interfaces / "lib" / "libedt_interfaces__rosidl_typesupport_fastrtps_c.so").is_file()
    python_msg = interfaces / "lib" / PYTHON_DIR / "site-packages" / "edt_interfaces" / "msg"
    assert (python_msg / "_tether_state.py").is_file()


@pytest.fixture()
def node_bed(ros: RosTestBed) -> Iterator[tuple[RosTestBed, list[Processes]]]:
    """The test's leased domain (``ros``) and the process groups it starts in the sourced
    workspace's environment (ended here, before ``ros`` ends its own)."""
    extra: list[Processes] = []
    yield ros, extra
    left = [pid for processes in extra for pid in processes.stop_all()]
    assert not left, f"processes still alive after SIGKILL: {left}"


def test_node_runs_from_the_install_tree_as_ros2_run_starts_it(workspace: Path, node_bed,
                                                               tmp_path: Path) -> None:
    bed, extra = node_bed
    env = sourced_env(workspace, bed.env)
    assert env[TAG_VARIABLE] == bed.tag  # the clean-up finds what runs in this environment
    prefix = package_prefix(env, "edt_tether")
    # The workspace overlays the venv, which has its own (editable) edt_tether in its ament index.
    assert prefix == workspace / "edt_tether"
    assert package_prefix(env, "edt_interfaces") == workspace / "edt_interfaces"
    env["PYTHONVERBOSE"] = "1"  # every import names the file it came from (stderr)
    processes = Processes(env, tmp_path, bed.tag)
    extra.append(processes)
    node = processes.start("actuator_node", [
        str(prefix / "lib" / "edt_tether" / "actuator_node"),
        "--ros-args", "-p", "from_res_u_ohm:=12.5", "-p", "control_period_s:=5.0"])

    probe = bed.probe("install_tree_probe")
    values = probe.get_parameters("actuator_node", ["from_res_u_ohm", "control_period_s", "max_command_ohm"],
                                  timeout_s=60.0)
    # The two -p overrides, and a default of the install tree's config/actuator.yaml.
    assert [v.double_value for v in values] == [12.5, 5.0, 1.0e6]

    # The code and the message extension modules that run are the install tree's, not the venv's.
    # (The C libraries they link, lib/libedt_interfaces__*.so, come from either copy: the wheels'
    # bootstrapper rebuilds LD_LIBRARY_PATH in random order. Both are built from msg_defs/.)
    with open(f"/proc/{node.popen.pid}/maps", encoding="utf-8") as maps:
        extensions = {line.split()[-1] for line in maps if "site-packages/edt_interfaces/" in line}
    site = workspace / "edt_interfaces" / "lib" / PYTHON_DIR / "site-packages" / "edt_interfaces"
    assert extensions and all(path.startswith(str(site)) for path in extensions), extensions
    node_source = workspace / "edt_tether" / "lib" / PYTHON_DIR / "site-packages" / "edt_tether" / "nodes"
    verbose = node.stderr_path.read_text(encoding="utf-8", errors="replace")
    imports = [line for line in verbose.splitlines() if "actuator_node.py" in line]
    assert imports and all(str(node_source / "actuator_node.py") in line for line in imports), imports[:5]

    os.killpg(node.popen.pid, signal.SIGINT)
    assert node.popen.wait(30.0) == 0


def test_the_package_alone_installs_its_launch_files_scenarios_and_layouts(tmp_path: Path) -> None:
    """A release builds the package directory alone: nothing it installs may come from outside it."""
    source = tmp_path / "ws" / "src" / "edt_tether"
    shutil.copytree(REPO / "src" / "edt_tether", source, symlinks=True,
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    links = [p for p in source.rglob("*") if p.is_symlink()]
    assert not links, f"the package must not link outside itself: {links}"
    colcon(["--log-base", str(tmp_path / "log"), "build", "--base-paths", str(source.parent),
            "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
           tmp_path, underlay_env(dict(os.environ)))
    share = tmp_path / "install" / "edt_tether" / "share" / "edt_tether"
    assert_shared_files(share, source)
    assert (share / "package.xml").read_bytes() == (REPO / "src" / "edt_tether" / "package.xml").read_bytes()


#: The unit tests ``colcon test`` runs here (``-k``): it collects all of setup.cfg's testpaths (an
#: import error anywhere in tests/unit fails it) and runs these, since this suite runs every unit
#: test itself already; running all of them again took 30-39 s of a test worker (2026-12-20).
COLCON_TEST_SELECTION = "test_cdr or test_transitions"


def test_colcon_test_runs_and_reports_the_unit_tests(tmp_path: Path) -> None:
    """``colcon test`` of edt_tether collects tests/unit (setup.cfg), runs the selected ones and
    ``colcon test-result`` counts them."""
    env = underlay_env(dict(os.environ))
    env["ROS_LOG_DIR"] = str(tmp_path / "ros_log")
    bases = ["--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install")]
    colcon(["--log-base", str(tmp_path / "log"), "build", "--base-paths", str(REPO / "src"), *bases],
           tmp_path, env)
    colcon(["--log-base", str(tmp_path / "log"), "test", "--base-paths", str(REPO / "src"), *bases,
            "--test-result-base", str(tmp_path / "results"),
            "--pytest-args", " -k", COLCON_TEST_SELECTION], tmp_path, env)  # colcon: a leading space
    report = colcon(["--log-base", str(tmp_path / "log"), "test-result", "--test-result-base",
                     str(tmp_path / "results"), "--all"], tmp_path, env).stdout
    collected = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p",
                                "no:cacheprovider", "-k", COLCON_TEST_SELECTION, str(REPO / "tests/unit")],
                               capture_output=True, text=True, timeout=300,
                               env={**os.environ, "AMENT_PREFIX_PATH": str(VENV)})
    counts = re.search(r"^(\d+)/(\d+) tests? collected \((\d+) deselected\)", collected.stdout, re.MULTILINE)
    assert counts is not None, collected.stdout[-500:]
    expected, everything = int(counts.group(1)), int(counts.group(2))
    assert everything > 500 and 10 <= expected < 100, collected.stdout[-500:]
    summary = re.search(r"^Summary: (\d+) tests, (\d+) errors, (\d+) failures, (\d+) skipped$", report,
                        re.MULTILINE)
    assert summary is not None, report
    assert [int(n) for n in summary.groups()] == [expected, 0, 0, 0], report
    junit = (tmp_path / "results" / "edt_tether" / "pytest.xml").read_text(encoding="utf-8")
    assert f'tests="{expected}"' in junit
