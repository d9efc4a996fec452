"""The harness ends every process it started, also stubborn ones and ones that left the group,
and runs a test only in a domain it leased.

No ROS here: plain Python children. A child that ignores SIGINT must be killed after the grace
period; a grandchild that escaped into its own session (``setsid``) is found by the
environment tag and killed too.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from system_harness import DOMAIN_BASE, DOMAIN_COUNT, DomainLease, RosTestBed, tagged_pids, wait_until

STUBBORN = ("import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); "
            "print('ignoring SIGINT', flush=True); time.sleep(600)")
#: Dies on SIGINT whatever it inherited: a background job of a non-interactive shell starts
#: with SIGINT ignored, and Python keeps an ignored SIGINT ignored (seen: pytest started that
#: way, the child outlived SIGINT and was killed, -9).
ESCAPING = ("import signal, subprocess, sys, time; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(600)'], "
            "start_new_session=True); time.sleep(600)")


def test_stop_all_ends_stubborn_and_escaped_processes(ros) -> None:
    stubborn = ros.processes.start("stubborn", [sys.executable, "-c", STUBBORN])
    escaping = ros.processes.start("escaping", [sys.executable, "-c", ESCAPING])
    wait_until(lambda: len(tagged_pids(ros.tag)) == 3, 10.0, "three tagged processes")
    # not a fixed sleep: once a SIGINT reached the stubborn child still importing site (0.2 s
    # after it was counted; the ROS wheels' bootstrapper re-executes Python), exit 1, not -9
    wait_until(lambda: "ignoring SIGINT" in stubborn.stdout_path.read_text(encoding="utf-8"), 10.0,
               "the stubborn child's SIGINT handler")

    left = ros.processes.stop_all()

    assert left == []
    assert tagged_pids(ros.tag) == []
    assert stubborn.popen.returncode == -9  # SIGINT ignored: killed after the grace period
    assert escaping.popen.returncode == -2  # SIGINT: KeyboardInterrupt


def test_a_test_bed_runs_only_in_a_domain_this_process_leased(ros, tmp_path: Path) -> None:
    assert ros.domain_id in DomainLease.held
    assert DOMAIN_BASE <= ros.domain_id < DOMAIN_BASE + DOMAIN_COUNT
    other = next(d for d in range(DOMAIN_BASE, DOMAIN_BASE + DOMAIN_COUNT) if d not in DomainLease.held)
    with pytest.raises(ValueError, match=f"domain {other} is not leased by this process"):
        RosTestBed(other, tmp_path, "unleased.")
    lease = DomainLease()
    try:
        assert lease.domain_id != ros.domain_id and lease.domain_id in DomainLease.held
    finally:
        lease.release()
    assert lease.domain_id not in DomainLease.held and ros.domain_id in DomainLease.held
