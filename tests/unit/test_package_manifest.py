"""Both package.xml files against what the packages use: a missing or an unused depend fails.

edt_tether: every module of the Python package and every installed launch file is parsed with
``ast``; each imported top-level name outside the standard library and the package itself maps
to a rosdep key through :data:`IMPORT_KEYS`, and those keys must equal the exec depends. The
same for setup.py (build depends) and for the tests ``colcon test`` runs (test depends, less
what the exec depends already bring). An import missing from the table fails too, so a new
dependency cannot slip past.

Every key must resolve: a ROS package (its package.xml is in the venv's ament prefix, except
the launch packages, which have no PyPI wheel), a key of rosdistro's ``rosdep/python.yaml``
(:data:`ROSDISTRO_KEYS`, with what was read there), or a pip key of the package's own
``rosdep.yaml`` whose PyPI project is pinned in requirements.txt.

edt_interfaces: the packages its .msg/.action fields name (plus action_msgs for an action)
must equal its depends and the DEPENDENCIES of rosidl_generate_interfaces in CMakeLists.txt.
"""

from __future__ import annotations

import ast
import configparser
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "src" / "edt_tether"
INTERFACES = REPO / "msg_defs" / "edt_interfaces"
OWN_IMPORTS = {"edt_tether"}

#: Import name -> rosdep key.
IMPORT_KEYS = {
    "rclpy": "rclpy",
    "rcl_interfaces": "rcl_interfaces",
    "builtin_interfaces": "builtin_interfaces",
    "std_msgs": "std_msgs",
    "rosgraph_msgs": "rosgraph_msgs",
    "diagnostic_msgs": "diagnostic_msgs",
    "geometry_msgs": "geometry_msgs",
    "visualization_msgs": "visualization_msgs",
    "lifecycle_msgs": "lifecycle_msgs",
    "action_msgs": "action_msgs",
    "edt_interfaces": "edt_interfaces",
    "ament_index_python": "ament_index_python",
    "launch": "launch",
    "launch_ros": "launch_ros",
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "setuptools": "python3-setuptools",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "control": "python3-control-pip",
    "numba": "python3-numba-pip",
    "dask": "python3-distributed-pip",
    "distributed": "python3-distributed-pip",
    "pyarrow": "python3-pyarrow-pip",
    "mcap": "python3-mcap-pip",
    "mcap_ros2": "python3-mcap-ros2-support-pip",
}
#: Keys read in rosdistro's rosdep/python.yaml (stored copy, commit 000730dc5f91, 2025), each with
#: a rule for Debian and for every Ubuntu release. Absent there: python3-control, python3-dask,
#: python3-distributed, python3-pyarrow, python3-mcap (and no -pip variants of them);
#: python3-numba has rules for Debian and Ubuntu bionic/focal only, none for noble (Jazzy).
ROSDISTRO_KEYS = {"python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib",
                  "python3-setuptools", "python3-pytest", "python3-hypothesis"}
#: ROS packages without a PyPI wheel: resolved by rosdep in a ROS installation only.
ROS_PACKAGES_NOT_FROM_PIP = {"launch", "launch_ros"}


def _imported_names(path: Path) -> dict[str, int]:
    """Top-level names of the absolute imports of a Python file -> first line that imports them."""
    found: dict[str, int] = {}
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            found.setdefault(name.split(".")[0], node.lineno)
    return found


def needed_keys(paths: list[Path]) -> dict[str, str]:
    """rosdep key -> where it is first imported, for the third-party imports of ``paths``."""
    keys: dict[str, str] = {}
    unknown = []
    for path in paths:
        for name, line in _imported_names(path).items():
            if name in sys.stdlib_module_names or name in OWN_IMPORTS or name == "__future__":
                continue
            if name not in IMPORT_KEYS:
                unknown.append(f"{path.relative_to(REPO)}:{line} imports {name}")
                continue
            keys.setdefault(IMPORT_KEYS[name], f"{path.relative_to(REPO)}:{line}")
    assert not unknown, "imports without a rosdep key in IMPORT_KEYS: " + "; ".join(unknown)
    return keys


def manifest(path: Path) -> dict[str, set[str]]:
    """Dependency tag -> keys of a format-3 package.xml."""
    root = ET.parse(path).getroot()
    assert root.tag == "package" and root.get("format") == "3", path
    tags: dict[str, set[str]] = {}
    for element in root:
        tags.setdefault(element.tag, set()).add((element.text or "").strip())
    return tags


def _compare(needed: dict[str, str], declared: set[str], what: str) -> None:
    missing = sorted(f"{key} (imported at {needed[key]})" for key in set(needed) - declared)
    unused = sorted(declared - set(needed))
    assert not missing and not unused, f"{what}: missing {missing}, unused {unused}"


def package_modules() -> list[Path]:
    return sorted((PACKAGE / "edt_tether").rglob("*.py")) + sorted((PACKAGE / "launch").glob("*.py"))


def colcon_test_files() -> list[Path]:
    """The test modules and conftests ``colcon test`` runs: setup.cfg's testpaths."""
    config = configparser.ConfigParser()
    config.read(PACKAGE / "setup.cfg")
    paths = [(PACKAGE / entry).resolve() for entry in config["tool:pytest"]["testpaths"].split()]
    assert paths and all(path.is_dir() for path in paths), paths
    return sorted(file for path in paths for file in path.rglob("*.py"))


@pytest.fixture(scope="module")
def tether_manifest() -> dict[str, set[str]]:
    return manifest(PACKAGE / "package.xml")


def test_exec_depends_are_the_imports_of_the_package(tether_manifest) -> None:
    declared = tether_manifest.get("exec_depend", set()) | tether_manifest.get("depend", set())
    _compare(needed_keys(package_modules()), declared, "exec depends")


def test_build_depends_are_the_imports_of_setup_py(tether_manifest) -> None:
    declared = (tether_manifest.get("buildtool_depend", set()) | tether_manifest.get("build_depend", set())
                | tether_manifest.get("depend", set()))
    _compare(needed_keys([PACKAGE / "setup.py"]), declared, "build depends")


def test_test_depends_are_the_imports_of_the_tests_colcon_runs(tether_manifest) -> None:
    exec_keys = set(needed_keys(package_modules()))
    needed = {key: where for key, where in needed_keys(colcon_test_files()).items() if key not in exec_keys}
    _compare(needed, tether_manifest.get("test_depend", set()), "test depends")


def _pinned_projects() -> set[str]:
    pins = set()
    for line in (REPO / "requirements.txt").read_text(encoding="utf-8").splitlines():
        match = re.match(r"^([A-Za-z0-9_.-]+)==", line.strip())
        if match:
            pins.add(match.group(1).lower().replace("_", "-"))
    return pins


def test_every_key_resolves(tether_manifest) -> None:
    own_keys = yaml.safe_load((PACKAGE / "rosdep.yaml").read_text(encoding="utf-8"))
    pinned = _pinned_projects()
    keys = set().union(*(tether_manifest.get(tag, set()) for tag in
                         ("depend", "exec_depend", "build_depend", "buildtool_depend", "test_depend")))
    unresolved = []
    for key in sorted(keys):
        if key in ROSDISTRO_KEYS or key in ROS_PACKAGES_NOT_FROM_PIP:
            continue
        if key in own_keys:
            for platform in ("debian", "ubuntu"):
                projects = own_keys[key][platform]["pip"]["packages"]
                unpinned = [p for p in projects if p.lower() not in pinned]
                if unpinned:
                    unresolved.append(f"{key}: {platform} installs {unpinned}, unpinned in requirements.txt")
            continue
        share = Path(sys.prefix) / "share" / key / "package.xml"
        if not share.is_file():
            unresolved.append(f"{key}: not a rosdistro key of ROSDISTRO_KEYS, not in rosdep.yaml, and no "
                              f"ROS package of that name in {Path(sys.prefix).name}")
    assert not unresolved, unresolved
    unused = sorted(set(own_keys) - keys)
    assert not unused, f"rosdep.yaml defines keys package.xml does not use: {unused}"


def test_interface_depends_are_the_packages_its_definitions_use() -> None:
    used = set()
    definitions = sorted(INTERFACES.glob("msg/*.msg")) + sorted(INTERFACES.glob("action/*.action"))
    for path in definitions:
        for line in path.read_text(encoding="utf-8").splitlines():
            field_type = line.split("#", 1)[0].strip().split(" ")[0]
            if "/" in field_type:
                used.add(field_type.split("/")[0])
    if list(INTERFACES.glob("action/*.action")):
        used.add("action_msgs")  # rosidl generates GoalInfo / GoalStatus types of action_msgs
    tags = manifest(INTERFACES / "package.xml")
    assert tags["depend"] == used
    assert tags["buildtool_depend"] == {"ament_cmake", "rosidl_default_generators"}
    assert tags["exec_depend"] == {"rosidl_default_runtime"}
    assert tags["member_of_group"] == {"rosidl_interface_packages"}
    cmake = (INTERFACES / "CMakeLists.txt").read_text(encoding="utf-8")
    listed = re.search(r"rosidl_generate_interfaces\([^)]*DEPENDENCIES ([^)]*)\)", cmake).group(1).split()
    assert set(listed) == used
    generated = re.findall(r'"((?:msg|action)/\w+\.(?:msg|action))"', cmake)
    assert sorted(generated) == sorted(str(p.relative_to(INTERFACES)) for p in definitions)


def test_a_missing_and_an_unused_depend_are_both_reported(tmp_path: Path) -> None:
    module = tmp_path / "module.py"
    module.write_text("import numpy\nfrom scipy.optimize import brentq\n", encoding="utf-8")
    with pytest.raises(AssertionError, match=r"missing \['python3-scipy.*unused \['python3-yaml'\]"):
        _compare({k: v for k, v in {"python3-numpy": "a", "python3-scipy": "b"}.items()},
                 {"python3-numpy", "python3-yaml"}, "exec depends")
    assert set(_imported_names(module)) == {"numpy", "scipy"}
