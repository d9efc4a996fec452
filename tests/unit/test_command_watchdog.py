"""The actuator's command watchdog in sim time: arming, trip, safe steps, clearing (issue 5)."""

from __future__ import annotations

import math

import pytest
from edt_tether.actuator import CommandWatchdog
from edt_tether.model.errors import ParameterError

PERIOD_S = 10.0
TIMEOUT_S = 50.0


def _fed(steps: range = range(5), timeout_s: float = TIMEOUT_S,
         period_s: float = PERIOD_S) -> CommandWatchdog:
    """A watchdog that has accepted the commands of ``steps`` (default 0..4: last at t = 40 s)."""
    watchdog = CommandWatchdog(timeout_s, period_s)
    for step in steps:
        assert watchdog.accept(step) is None
    return watchdog


def test_never_trips_before_the_first_command() -> None:
    watchdog = CommandWatchdog(TIMEOUT_S, PERIOD_S)
    assert not watchdog.armed
    assert list(watchdog.poll(1.0e6)) == []
    assert (watchdog.tripped, watchdog.trips) == (False, 0)


def test_trips_when_the_timeout_has_passed_since_the_last_command_step() -> None:
    watchdog = _fed()
    for now_s in (40.0, 60.0, 80.0, 89.999):
        assert list(watchdog.poll(now_s)) == []
        assert not watchdog.tripped
    # 90 s - 40 s = 50 s = the timeout: step 8, the newest whose command is a period late, is
    # the first safe state (step 9's command may still come: its state has just gone out)
    assert list(watchdog.poll(90.0)) == [8]
    assert (watchdog.tripped, watchdog.trips, watchdog.trip_step) == (True, 1, 8)


def test_each_step_the_clock_reaches_is_due_once() -> None:
    watchdog = _fed()
    assert list(watchdog.poll(90.0)) == [8]
    assert list(watchdog.poll(90.0)) == []
    assert list(watchdog.poll(99.0)) == []
    assert list(watchdog.poll(100.0)) == [9]
    # a clock that jumps: every step in between, once
    assert list(watchdog.poll(130.0)) == [10, 11, 12]
    # a clock that goes back answers nothing again
    assert list(watchdog.poll(120.0)) == []
    assert list(watchdog.poll(140.0)) == [13]
    assert (watchdog.last_answered_step, watchdog.trips) == (13, 1)


def test_the_safe_states_start_at_the_step_of_the_trip() -> None:
    """Steps the clock passed before the trip (the plant went on without answers) get none."""
    watchdog = _fed()
    assert list(watchdog.poll(120.0)) == [11]
    assert watchdog.trip_step == 11


def test_a_timeout_shorter_than_a_period_trips_between_steps() -> None:
    watchdog = _fed(timeout_s=5.0)
    assert list(watchdog.poll(44.0)) == []
    assert not watchdog.tripped
    # tripped at 45 s, but step 4 has its command's state: the next step is the first safe one
    assert list(watchdog.poll(45.0)) == []
    assert watchdog.tripped
    # step 5's command has until 60 s
    assert list(watchdog.poll(50.0)) == []
    assert list(watchdog.poll(60.0)) == [5]


def test_float_round_off_of_periods_and_stamps_does_not_delay_a_step() -> None:
    # 7 * 0.1 = 0.7000000000000001 and 0.7 / 0.1 = 6.999999999999999 in floats
    watchdog = _fed(steps=range(8), timeout_s=0.3, period_s=0.1)
    assert watchdog.step_at(0.7) == 7
    assert watchdog.step_at(0.7 - 1.0e-3) == 6
    assert list(watchdog.poll(0.999)) == []
    # 1.0 - 0.7000000000000001 = 0.29999999999999993 < 0.3: still the timeout
    assert list(watchdog.poll(1.0)) == [9]
    # a stamp rounded to the nanosecond
    assert list(watchdog.poll(round(11 * 0.1 * 1e9) / 1e9)) == [10]


def test_the_next_command_clears_it_and_reports_the_outage() -> None:
    watchdog = _fed()
    assert list(watchdog.poll(130.0)) == [12]
    assert watchdog.last_answered_step == 12
    # steps 5..12 are newer than the last command (4) and not newer than the safe state 12;
    # step 13's command (its state has just gone out) is still welcome
    assert watchdog.answered(5) and watchdog.answered(12)
    assert not watchdog.answered(4) and not watchdog.answered(13)
    assert watchdog.accept(14) == 100.0  # (14 - 4) * 10 s
    assert not watchdog.tripped
    assert not watchdog.answered(13)  # now stale by the step order alone, not by the watchdog
    assert list(watchdog.poll(180.0)) == []
    # re-armed from the new command: trips again at 140 s + 50 s
    assert list(watchdog.poll(190.0)) == [18]
    assert (watchdog.trips, watchdog.trip_step) == (2, 18)


def test_zero_timeout_is_off() -> None:
    watchdog = _fed(timeout_s=0.0)
    assert not watchdog.armed
    assert list(watchdog.poll(1.0e9)) == []
    assert (watchdog.tripped, watchdog.trips) == (False, 0)


def test_switching_off_clears_a_trip_and_switching_on_rearms() -> None:
    watchdog = _fed()
    assert list(watchdog.poll(90.0)) == [8]
    watchdog.set_timeout(0.0)
    assert not watchdog.tripped
    assert list(watchdog.poll(200.0)) == []
    watchdog.set_timeout(TIMEOUT_S)
    assert list(watchdog.poll(210.0)) == [20]
    assert watchdog.trips == 2


def test_a_command_after_a_restart_resets_the_answered_steps() -> None:
    """A resynchronised (older) step sequence: the watchdog follows the accepted step."""
    watchdog = _fed()
    assert list(watchdog.poll(150.0)) == [14]
    assert watchdog.accept(2) == -20.0
    assert (watchdog.last_command_step, watchdog.last_answered_step) == (2, 2)
    assert not watchdog.answered(3)


@pytest.mark.parametrize(("timeout_s", "period_s", "words"), [
    (-1.0, PERIOD_S, "watchdog_timeout_s = -1.0"),
    (math.nan, PERIOD_S, "watchdog_timeout_s = nan"),
    (math.inf, PERIOD_S, "watchdog_timeout_s = inf"),
    (TIMEOUT_S, 0.0, "period_s = 0.0"),
    (TIMEOUT_S, -10.0, "period_s = -10.0"),
])
def test_bad_settings_are_refused_naming_the_value(timeout_s: float, period_s: float, words: str) -> None:
    with pytest.raises(ParameterError, match=words.replace(".", r"\.")):
        CommandWatchdog(timeout_s, period_s)


def test_set_timeout_refuses_a_negative_value_and_keeps_the_old_one() -> None:
    watchdog = _fed()
    with pytest.raises(ParameterError, match=r"watchdog_timeout_s = -5\.0 must be finite and >= 0"):
        watchdog.set_timeout(-5.0)
    assert watchdog.timeout_s == TIMEOUT_S
