"""The controller's ROS-free core (issue 12, thin nodes): law installation, Maneuver goals, checks.

controller_node only wires these to its parameters, the action server and /diagnostics.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from edt_tether.control.base import ControlMode
from edt_tether.model.errors import ParameterError
from edt_tether.protocol.checks import bad_fields, stamp_matches
from edt_tether.protocol.goals import GoalTracker, goal_rejection
from edt_tether.protocol.laws import LawSwitch
from edt_tether.protocol.monitors import ActuatorCheck, HoldMonitor, monitor_errors
from edt_tether.scenario import Scenario


@pytest.fixture
def switch(equilibria):
    solved: list[tuple[float, int]] = []

    def solve(name: str, res_u_ohm: float, quadrant: int, _tether):
        solved.append((res_u_ohm, quadrant))
        if res_u_ohm == 99.0:
            raise ParameterError(f"{name} = 99 ohm has no relative equilibrium in quadrant {quadrant}")
        return equilibria.get(res_u_ohm, quadrant)

    laws = LawSwitch(solve)
    laws.solved = solved
    laws.check(Scenario())
    return laws


def test_the_first_law_flies_the_scenarios_maneuver_from_t_0(switch, equilibria) -> None:
    law = switch.begin()
    assert (law.start, law.target) == (equilibria.get(10.0, 3), equilibria.get(50.0, 3))
    assert law.start_time_s == 0.0 and law.reference_start_m is None
    assert law.control.limit_m is None  # taken from the first state, as simulate() does
    assert law.control.target_x_m == law.target.x_m
    assert law.controller.command(0.0, law.start.state).mode is ControlMode.FEEDBACK_LINEARIZATION
    assert switch.solved == [(10.0, 3), (50.0, 3)]  # each equilibrium solved once


def test_a_law_setting_rebuilds_the_law_for_the_maneuver_in_progress(switch) -> None:
    first = switch.begin()
    first.control.limit_m = 1234.0
    switch.check(Scenario(controller="hybrid"))
    assert switch.request({"controller": "hybrid"}) is False
    assert switch.pending and switch.law is first  # in place only at the next state
    assert switch.install(500.0, -3000.0) is False
    law = switch.law
    assert (law.start, law.target, law.start_time_s, law.reference_start_m) == (
        first.start, first.target, 0.0, None)
    assert law.control.limit_m == 1234.0 and type(law.controller).__name__ == "HybridController"
    assert not switch.pending


def test_a_retarget_starts_a_new_maneuver_from_the_old_target_at_the_next_state(switch, equilibria) -> None:
    first = switch.begin()
    first.control.limit_m = 1234.0
    switch.check(Scenario(to_res_u_ohm=10.0))
    assert switch.request({"to_res_u_ohm": 10.0}) is True
    # a later parameter of the same update keeps the retarget
    assert switch.request({"maneuver_time_s": 1.0}) is True
    assert switch.install(40000.0, -3100.0) is True
    law = switch.law
    assert law.start is first.target and law.target == equilibria.get(10.0, 3)
    assert (law.start_time_s, law.reference_start_m, law.control.limit_m) == (40000.0, -3100.0, None)


def test_a_goal_forces_a_new_maneuver_and_a_refused_target_changes_nothing(switch) -> None:
    first = switch.begin()
    with pytest.raises(ParameterError, match="to_res_u_ohm = 99 ohm has no relative equilibrium"):
        switch.check(Scenario(to_res_u_ohm=99.0))
    assert switch.law is first and not switch.pending
    assert switch.request({}, force_new_maneuver=True) is True


def test_known_equilibria_are_not_solved_again(equilibria) -> None:
    known = {(10.0, 3): equilibria.get(10.0, 3), (50.0, 3): equilibria.get(50.0, 3)}
    laws = LawSwitch(lambda *_args: pytest.fail("solved again"), known)
    laws.check(Scenario())
    assert laws.begin().target is known[(50.0, 3)]


def _law(start_time_s: float = 1000.0):
    return SimpleNamespace(start_time_s=start_time_s, target=SimpleNamespace(x_m=-3000.0, y_m=-2000.0),
                           scenario=SimpleNamespace(maneuver_time_s=3000.0, convergence_x_tolerance_m=0.5,
                                                    convergence_y_bound_m=2.5))


def test_a_goal_ends_after_the_reference_plus_the_settle_time_with_its_verdict() -> None:
    tracker = GoalTracker()
    law = _law()
    assert tracker.track(2000.0, -2990.0, -2010.0, law, settle_time_s=500.0) is None
    assert tracker.feedback(2500.0, -2995.0, -2001.0, -2996.0, law) == (0.5, 1.0, -1.0, 1500.0)
    assert tracker.track(4490.0, -3000.1, -1999.0, law, 500.0) is None
    end = tracker.track(4500.0, -3000.4, -1998.0, law, 500.0)
    assert end.success is True and end.final_error_m == pytest.approx(0.4)
    assert end.message == "reached the target at t = 4500 s: error (-0.400, 2.000) m"
    assert end.y_peak_to_peak_m == pytest.approx(12.0)  # -2010 .. -1998
    assert tracker.states == 3


def test_a_goal_outside_the_bounds_misses_and_a_cancel_has_no_final_error() -> None:
    tracker = GoalTracker()
    end = tracker.track(5000.0, -3000.0, -1990.0, _law(), 0.0)
    assert end.success is False and end.message == "missed the target at t = 5000 s: error (0.000, 10.000) m"
    assert tracker.feedback(9000.0, 0.0, 0.0, 0.0, _law())[0] == 1.0  # progress stops at 1
    canceled = GoalTracker().end(None, "canceled; the law keeps the new target")
    assert canceled.success is None and math.isnan(canceled.final_error_m)
    assert canceled.y_peak_to_peak_m == 0.0


@pytest.mark.parametrize(("fields", "reason"), [
    (("", 0, 50.0, 3000.0), None),
    (("fl", 4, 0.0, 1.0e-3), None),
    (("pid", 0, 50.0, 3000.0), "controller 'pid' must be empty or one of linear, fl, hybrid, scheduled"),
    (("", 2, 50.0, 3000.0), "quadrant 2 must be 0 (unchanged), 3 or 4"),
    (("", 0, math.nan, 3000.0), "target_res_u_ohm = nan must be in [0, 1e5] ohm"),
    (("", 0, -1.0, 3000.0), "target_res_u_ohm = -1.0 must be in [0, 1e5] ohm"),
    (("", 0, 50.0, 0.0), "maneuver_time_s = 0.0 must be in [0.001, 1e9] s"),
    (("", 0, 50.0, math.inf), "maneuver_time_s = inf must be in [0.001, 1e9] s"),
])
def test_goal_rejection_names_the_field_and_its_range(fields, reason) -> None:
    assert goal_rejection(*fields) == reason


def test_monitor_errors_lists_the_actuator_check_first() -> None:
    check, holds = ActuatorCheck(1.0, 10.0), HoldMonitor(5.0)
    assert monitor_errors(check, holds) == []
    holds.hold(0.0, 3.0, "FAULT", "m")
    holds.hold(10.0, 3.0, "FAULT", "m")
    check.mismatch(30.0, 10.0, 20.0, 5.0)
    assert [text.split(":")[0] for text in monitor_errors(check, holds)] == [
        "actuator not following",
        "holding Res_u = 3.0 ohm for 10 s (longer than max_hold_time_s = 5 s, since t = 0 s)"]


def test_stamps_match_their_step_within_a_microsecond() -> None:
    def stamp(ns: int):
        return SimpleNamespace(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    assert stamp_matches(stamp(12_000_001_000), 12.0) and stamp_matches(stamp(11_999_999_000), 12.0)
    assert not stamp_matches(stamp(12_000_001_001), 12.0)


def test_bad_fields_names_the_first_bad_field() -> None:
    msg = SimpleNamespace(a=1.0, b=-2.0, c=math.inf)
    assert bad_fields(msg, ("a", "b", "c")) == "c = inf is not finite"
    assert bad_fields(msg, ("a", "b"), non_negative=("b",)) == "b = -2.0 is negative"
    assert bad_fields(msg, ("a", "b"), limit=1.5) == "b = -2.0 is beyond +-1.5"
    assert bad_fields(msg, ("a", "b")) is None
