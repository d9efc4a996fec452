"""The bookkeeping behind a node's /diagnostics without rclpy (edt_tether.protocol.status)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from edt_tether.protocol import status as status_module
from edt_tether.protocol.status import ERROR, OK, WARN, NodeStatus


class Recorded(NodeStatus):
    """Keeps what would go out on /diagnostics."""

    def __init__(self, period_s: float = 1.0) -> None:
        super().__init__(period_s)
        self.sent: list[tuple[bytes, str, list[tuple[str, str]]]] = []

    def publish(self) -> None:
        self.sent.append((self.level, self.message, self.snapshot()))


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> Clock:
    clock = Clock()
    monkeypatch.setattr(status_module.time, "monotonic", clock)
    return clock


def test_levels_are_the_diagnostic_status_bytes() -> None:
    code = ("from diagnostic_msgs.msg import DiagnosticStatus as D; "
            "print(D.OK == b'\\x00', D.WARN == b'\\x01', D.ERROR == b'\\x02')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["True", "True", "True"]
    assert (OK, WARN, ERROR) == (b"\x00", b"\x01", b"\x02")


def test_values_and_counters_go_out_sorted_as_text(clock: Clock) -> None:
    status = Recorded()
    status.set(step=3, applied_ohm=12.5, switch=None)
    status.count("held_states", 2)
    status.tick(idle=True)
    assert status.sent == [(OK, "ok", [("applied_ohm", "12.5"), ("held_states", "2"), ("step", "3"),
                                       ("switch", "")])]


def test_a_change_goes_out_when_idle_or_with_the_heartbeat_never_per_step(clock: Clock) -> None:
    status = Recorded(period_s=1.0)
    status.tick(idle=True)
    status.count("steps")
    clock.now += 0.5
    status.tick(idle=False)  # busy, no heartbeat due, nothing urgent
    assert len(status.sent) == 1
    status.tick(idle=True)
    assert len(status.sent) == 2
    clock.now += 0.5
    status.tick(idle=False)  # unchanged: not sent again before the heartbeat
    assert len(status.sent) == 2
    clock.now += 0.5
    status.tick(idle=False)
    assert len(status.sent) == 3


def test_a_warning_holds_for_five_heartbeats_and_an_error_stays(clock: Clock) -> None:
    status = Recorded(period_s=1.0)
    status.warn("stale_states: step 3 after 4")
    status.tick(idle=False)  # urgent: out at the next tick even while busy
    assert status.sent[-1][:2] == (WARN, "stale_states: step 3 after 4")
    clock.now += 4.9
    status.tick(idle=True)
    assert status.level == WARN
    clock.now += 0.1
    status.tick(idle=True)
    assert status.level == OK and status.sent[-1][:2] == (OK, "ok")
    status.status(ERROR, "plant at t = 10 s: boom")
    assert status.sent[-1][:2] == (ERROR, "plant at t = 10 s: boom")  # at once, no tick
    status.warn("rejected_states: x")
    assert status.level == ERROR and status.values["last_error"] == "rejected_states: x"


def test_show_errors_publishes_the_first_error_at_once_and_later_texts_with_the_next_publication(
        clock: Clock) -> None:
    status = Recorded()
    status.show_errors(["actuator not following: a"])
    assert status.sent[-1][:2] == (ERROR, "actuator not following: a")
    status.show_errors(["actuator not following: b", "holding: c"])
    assert len(status.sent) == 1 and status.message == "actuator not following: b; holding: c"
    status.show_errors([])
    assert status.level == OK and status.message == "ok"
    status.tick(idle=False)  # the return to OK is urgent
    assert status.sent[-1][:2] == (OK, "ok")
