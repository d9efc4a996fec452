"""The controller's monitors without rclpy (edt_tether.protocol.monitors)."""

from __future__ import annotations

from edt_tether.protocol.monitors import ActuatorCheck, HoldMonitor


def test_a_hold_warns_then_errs_after_max_hold_time_and_ends_on_a_valid_state() -> None:
    hold = HoldMonitor(max_hold_s=600.0)
    first = hold.hold(100.0, 12.5, "NEAR_STRAIGHT", "tension near yield")
    assert first.started and first.error is None and not first.level_changed
    assert first.text == ("holding Res_u = 12.5 ohm at t = 100 s: state status NEAR_STRAIGHT "
                          "(tension near yield)")
    assert not hold.hold(700.0, 12.5, "NEAR_STRAIGHT", "x").level_changed  # 600 s: not longer yet
    late = hold.hold(710.0, 12.5, "NEAR_STRAIGHT", "tension near yield")
    assert late.error_started and late.level_changed and not late.started
    assert late.error == ("holding Res_u = 12.5 ohm for 610 s (longer than max_hold_time_s = 600 s, "
                          "since t = 100 s): state status NEAR_STRAIGHT (tension near yield)")
    assert not hold.hold(720.0, 12.5, "NEAR_STRAIGHT", "x").error_started  # logged once
    assert hold.end(730.0) == ("state status OK at t = 730 s: the law runs again after 4 held states "
                               "(630 s of sim time held)")
    assert not hold.holding and hold.error is None


def test_max_hold_time_zero_never_errs_and_raising_it_clears_the_error() -> None:
    hold = HoldMonitor(max_hold_s=0.0)
    hold.hold(0.0, 1.0, "FAULT", "m")
    assert hold.hold(1.0e6, 1.0, "FAULT", "m").error is None
    hold = HoldMonitor(max_hold_s=10.0)
    hold.hold(0.0, 1.0, "FAULT", "m")
    assert hold.hold(20.0, 1.0, "FAULT", "m").error is not None
    hold.max_hold_s = 100.0
    cleared = hold.hold(30.0, 1.0, "FAULT", "m")
    assert cleared.error is None and cleared.level_changed


def test_actuator_check_errs_after_mismatch_time_from_the_first_command_not_followed() -> None:
    check = ActuatorCheck(mismatch_ohm=1.0, mismatch_time_s=300.0)
    assert not check.mismatched(20.0, 20.5) and check.mismatched(20.0, 21.5)
    assert check.mismatch(110.0, 100.0, 20.0, 10.0).error is None  # 10 s
    update = check.mismatch(400.0, 390.0, 20.0, 10.0)  # 300 s since t = 100 s
    assert update.error_started
    assert update.error == ("actuator not following: commanded 20.0 ohm, applied 10.0 ohm for 300 s "
                            "(since t = 100 s)")
    assert not check.mismatch(410.0, 400.0, 20.0, 10.0).error_started
    assert check.follows() is True and check.error is None and check.since_s is None
    assert check.follows() is False
