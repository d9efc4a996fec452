"""Fixtures of the system tests; the harness itself is system_harness.py (see its docstring)."""

from __future__ import annotations

import itertools
import os
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest
from edt_tether.tools.launcher import DISCOVERY_PROFILE_VARIABLE, discovery_profile
from system_harness import DomainLease, RosTestBed, tagged_pids

_test_numbers = itertools.count()


@pytest.fixture(scope="session")
def _session_tag(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """This pytest process's tag prefix; at the end no process carrying it may be alive."""
    tag = f"pytest{os.getpid()}-"
    saved = {key: os.environ.get(key) for key in ("ROS_LOG_DIR", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                                  DISCOVERY_PROFILE_VARIABLE)}
    # The probes' rcl logging and discovery read these at their first init in this process; the
    # launcher's discovery profile (frequent announcements: nodes found in ~1 s, not ~4 s) is
    # this process's too, and the harness gives it to every node it starts.
    os.environ["ROS_LOG_DIR"] = str(tmp_path_factory.mktemp("probe_ros_log"))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ[DISCOVERY_PROFILE_VARIABLE] = str(discovery_profile(tmp_path_factory.mktemp("dds")))
    yield tag
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
    left = tagged_pids(tag)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes left behind by the system tests: {left}"


@pytest.fixture()
def ros(request: pytest.FixtureRequest, tmp_path: Path, _session_tag: str) -> Iterator[RosTestBed]:
    """An isolated ROS graph for one test; every process and probe is ended afterwards.

    Its domain is leased for the test's whole run (:class:`DomainLease`), from every pytest
    process of the machine (xdist workers, concurrent runs).
    """
    lease = DomainLease()
    # The trailing "." keeps test 1's tag from being a prefix of test 10's.
    bed = RosTestBed(lease.domain_id, tmp_path, f"{_session_tag}{next(_test_numbers)}.")
    try:
        yield bed
    finally:
        try:
            left = bed.close()
        finally:
            lease.release()
        report = getattr(request.node, "rep_call", None)
        if report is not None and report.failed:
            print(bed.processes.output())
    assert not left, f"processes still alive after SIGKILL: {left}"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "serial: a run whose wall-clock timing needs a free core (realtime deadlines every "
        "10 ms, or a scheduled kill the launcher must see on time); make test runs these first, one "
        "at a time")


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """Keep each phase's report on the item, so that ``ros`` can print node output on failure."""
    report = yield
    setattr(item, f"rep_{report.when}", report)
    return report
