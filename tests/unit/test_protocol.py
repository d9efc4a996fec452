"""The node layer's ROS-free protocol pieces (issue 12): step sequencing with an Enum verdict."""

from __future__ import annotations

import subprocess
import sys

from edt_tether.protocol.sequencing import StepSequence, Verdict


def test_protocol_modules_import_without_rclpy() -> None:
    code = ("import sys, edt_tether.protocol.sequencing, edt_tether.protocol.join, edt_tether.plan, "
            "edt_tether.protocol.laws, edt_tether.protocol.goals, edt_tether.protocol.monitors, "
            "edt_tether.protocol.status, edt_tether.protocol.checks, edt_tether.loop, "
            "edt_tether.contract, edt_tether.tools.lifecycle; print('rclpy' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


def test_steps_are_accepted_in_order_and_a_stale_or_far_one_is_refused() -> None:
    steps = StepSequence(max_jump=5)
    assert [steps.check(k) for k in (0, 1, 3)] == [Verdict.OK, Verdict.OK, Verdict.OK]
    assert steps.check(3) is Verdict.STALE and steps.last == 3
    assert steps.check(2) is Verdict.STALE
    assert steps.check(100) is Verdict.JUMP and steps.last == 3
    assert steps.check(4) is Verdict.OK
    assert not Verdict.STALE.accepted and not Verdict.JUMP.accepted and Verdict.RESYNC.accepted
    assert f"{Verdict.JUMP}_states" == "jump_states"  # the diagnostics counter's name


def test_three_increasing_refused_steps_resync_the_sequence() -> None:
    steps = StepSequence(max_jump=2)
    steps.check(0)
    assert [steps.check(k) for k in (50, 51, 52)] == [Verdict.JUMP, Verdict.JUMP, Verdict.RESYNC]
    assert steps.last == 52
    assert steps.check(53) is Verdict.OK
