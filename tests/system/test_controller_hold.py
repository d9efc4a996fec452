"""The controller holds on states outside the model's validity and checks that the actuator follows
(issue 5).

The controller runs alone; the test stands in for plant and actuator: it publishes TetherStates
at the loop QoS, all at the start equilibrium of the controller's defaults (Fig. 8, 10 ohm,
quadrant 3) with the tension, current, ... the core's model gives there, and sets each state's
res_u_ohm (the Res_u applied over the step before it) from the command the controller sent for
the previous step. The law's commands are compared with the same law built by the core
(``edt_tether.scenario.build``) and called at the same times in the same order.

- steps 0-2 (OK): the law's commands (MODE_FEEDBACK_LINEARIZATION);
- steps 3-7 (NEAR_STRAIGHT, the last NEAR_ZERO_CURRENT): MODE_HOLD with exactly the command of
  step 2, ``held_states`` 1..5, WARN naming status, status_message, t and the held value; with
  ``max_hold_time_s`` 30 s the hold from t = 30 s is longer than that at t = 40 s: ERROR;
- step 8 (OK): the law again, level OK;
- steps 9-11 applied 5 ohm above the previous command (threshold 1 ohm), with
  ``actuator_mismatch_time_s`` 30 s: OK at 20 s of mismatch, ERROR at 30 s with the message;
  step 12 follows: OK again; a 0.5 ohm difference (step 1) is not a mismatch;
- ``hold_on_invalid_status`` false: the law runs on a NEAR_STRAIGHT state (step 13);
- a negative ``max_hold_time_s`` is refused with the reason, at run time and at start-up.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from edt_interfaces.msg import ResistanceCommand, TetherState
from edt_tether.nodes.common import (
    DIAGNOSTICS_QOS,
    DIAGNOSTICS_TOPIC,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    to_stamp,
)
from edt_tether.scenario import Scenario, build
from rcl_interfaces.msg import ParameterType
from system_harness import ERROR_LEVEL, OK_LEVEL, START_TIMEOUT_S, WARN_LEVEL, diagnostic_level, wait_until

NODE = "controller_node"
PERIOD_S = 10.0
MAX_HOLD_S = 30.0
MISMATCH_TIME_S = 30.0
#: Applied - commanded during the mismatch (the threshold actuator_mismatch_ohm is 1 ohm).
MISMATCH_OHM = 5.0
BELOW_THRESHOLD_OHM = 0.5
NODE_ARGS = ("-p", f"max_hold_time_s:={MAX_HOLD_S}", "-p", f"actuator_mismatch_time_s:={MISMATCH_TIME_S}",
             "-p", "diagnostics_period_s:=0.2")
OK, WARN, ERROR = OK_LEVEL, WARN_LEVEL, ERROR_LEVEL
FL = ResistanceCommand.MODE_FEEDBACK_LINEARIZATION
EXIT_CONFIG = 2


class _Loop:
    """The test's side of the loop: states out, commands and the controller's /diagnostics in."""

    def __init__(self, ros: Any, record_commands: bool = True) -> None:
        self.ros = ros
        self.setup = build(Scenario())
        start = self.setup.start
        self.start = start
        self.res_i_ohm = self.setup.model.inherent_resistance_ohm
        self.evaluation = self.setup.model.evaluate(start.x_m, start.y_m, 0.0, 0.0, start.res_total_ohm)
        self.probe = ros.probe()
        self.commands: list[ResistanceCommand] = []
        if record_commands:
            self.record_commands()
        self.statuses: list[DiagnosticStatus] = []
        self.probe.node.create_subscription(
            DiagnosticArray, DIAGNOSTICS_TOPIC,
            lambda array: self.statuses.extend(s for s in array.status if s.name == NODE), DIAGNOSTICS_QOS)
        self.publisher = self.probe.publisher(TETHER_STATE_TOPIC, TetherState)
        self.sent: list[TetherState] = []

    def record_commands(self) -> None:
        """Subscribe the command reader (the loop's next node)."""
        self.commands = self.probe.record(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)

    def state(self, step: int, status: int = TetherState.STATUS_OK, status_message: str = "",
              applied_offset_ohm: float = 0.0, x_offset_m: float = 0.0) -> TetherState:
        """State ``step`` at the start equilibrium (+ ``x_offset_m``); applied = the previous
        command + offset."""
        previous = self.commands[-1].res_u_ohm if self.commands else self.start.res_u_ohm
        applied = previous + applied_offset_ohm
        ev = self.evaluation
        msg = TetherState(x_m=self.start.x_m + x_offset_m, y_m=self.start.y_m, x_dot_m_s=0.0, y_dot_m_s=0.0,
                          tension_n=ev.tension_n, current_a=ev.current_a, emf_v=ev.emf_v,
                          alpha_rad=ev.alpha_rad, radius_of_curvature_m=ev.radius_m,
                          res_total_ohm=applied + self.res_i_ohm, res_u_ohm=applied, step=step,
                          status=status, status_message=status_message)
        msg.header.stamp = to_stamp(step * PERIOD_S)
        msg.header.frame_id = "orbital"
        return msg

    def send(self, step: int, status: int = TetherState.STATUS_OK, status_message: str = "",
             applied_offset_ohm: float = 0.0, x_offset_m: float = 0.0) -> ResistanceCommand:
        """State ``step`` (see :meth:`state`); the command answering it."""
        msg = self.state(step, status, status_message, applied_offset_ohm, x_offset_m)
        self.publisher.publish(msg)
        self.sent.append(msg)
        wait_until(lambda: self.commands and self.commands[-1].step == step, 10.0,
                   f"the command of step {step}", self.ros.processes)
        assert [c.step for c in self.commands] == [m.step for m in self.sent]
        return self.commands[-1]

    def law(self, step: int) -> float:
        """What the core's law (same scenario, same call order) commands for the last state sent."""
        msg = self.sent[-1]
        out = self.setup.controller.command(step * PERIOD_S, (msg.x_m, msg.x_dot_m_s, msg.y_m, msg.y_dot_m_s))
        return max(out.res_u_ohm, 0.0)

    def diagnostics(self, step: int) -> tuple[int, str, dict[str, str]]:
        """Level, message and values of the newest /diagnostics status after state ``step``."""
        def after() -> list[DiagnosticStatus]:
            return [s for s in self.statuses if any(kv.key == "last_step" and kv.value == str(step)
                                                    for kv in s.values)]

        wait_until(lambda: after(), 10.0, f"/diagnostics after step {step}", self.ros.processes)
        status = after()[-1]
        return diagnostic_level(status.level), status.message, {kv.key: kv.value for kv in status.values}


def test_holds_on_flagged_states_escalates_resumes_and_checks_the_actuator(ros) -> None:
    ros.processes.start_node(NODE, extra=NODE_ARGS)
    loop = _Loop(ros)
    wait_until(lambda: loop.publisher.get_subscription_count() >= 1 and loop.statuses, START_TIMEOUT_S,
               "the controller's subscription and /diagnostics", ros.processes)

    # OK states: the law (a 0.5 ohm difference of the applied value is below the threshold).
    for step in range(3):
        command = loop.send(step, applied_offset_ohm=BELOW_THRESHOLD_OHM if step == 1 else 0.0)
        assert (command.mode, command.res_u_ohm) == (FL, loop.law(step))
    level, message, values = loop.diagnostics(2)
    assert (level, values["holding"], values.get("held_states"), values.get("actuator_mismatch_steps")) == (
        OK, "False", None, None)
    last_law = loop.commands[-1]

    # Flagged states: the command of step 2 again, as MODE_HOLD; WARN, then ERROR after 30 s.
    command = loop.send(3, TetherState.STATUS_NEAR_STRAIGHT, "tension near yield")
    level, message, values = loop.diagnostics(3)
    assert level == WARN
    assert message == (f"holding Res_u = {last_law.res_u_ohm!r} ohm at t = 30 s: state status "
                       "NEAR_STRAIGHT (tension near yield)")
    assert (values["held_states"], values["holding"]) == ("1", "True")
    for step in (4, 5, 6):
        command = loop.send(step, TetherState.STATUS_NEAR_STRAIGHT, "tension near yield",
                            x_offset_m=25.0 if step == 5 else 0.0)
    level, message, values = loop.diagnostics(6)  # held for 30 s: not longer than max_hold_time_s
    assert (level, values["held_states"]) == (WARN, "4")
    loop.send(7, TetherState.STATUS_NEAR_ZERO_CURRENT, "current near zero")
    level, message, values = loop.diagnostics(7)
    assert level == ERROR
    assert message == (f"holding Res_u = {last_law.res_u_ohm!r} ohm for 40 s (longer than max_hold_time_s "
                       "= 30 s, since t = 30 s): state status NEAR_ZERO_CURRENT (current near zero)")
    assert (values["held_states"], values["holding"]) == ("5", "True")
    for held in loop.commands[3:8]:
        assert (held.mode, held.res_u_ohm, held.x_ref_m, held.x_ref_dot_m_s) == (
            ResistanceCommand.MODE_HOLD, last_law.res_u_ohm, last_law.x_ref_m, last_law.x_ref_dot_m_s)

    # OK again: the law runs, the level is OK.
    command = loop.send(8)
    assert (command.mode, command.res_u_ohm) == (FL, loop.law(8))
    level, message, values = loop.diagnostics(8)
    assert (level, message, values["holding"], values["held_states"]) == (OK, "ok", "False", "5")

    # The actuator applies 5 ohm more than commanded: ERROR once that has lasted 30 s (since t = 80 s).
    for step in (9, 10):
        command = loop.send(step, applied_offset_ohm=MISMATCH_OHM)
        assert (command.mode, command.res_u_ohm) == (FL, loop.law(step))
    level, message, values = loop.diagnostics(10)  # 20 s of mismatch
    assert (level, values["actuator_mismatch_steps"], values["actuator_following"]) == (OK, "2", "True")
    commanded = loop.commands[-1].res_u_ohm
    command = loop.send(11, applied_offset_ohm=MISMATCH_OHM)
    assert (command.mode, command.res_u_ohm) == (FL, loop.law(11))  # it keeps commanding
    level, message, values = loop.diagnostics(11)
    assert level == ERROR
    assert message == (f"actuator not following: commanded {commanded!r} ohm, applied "
                       f"{commanded + MISMATCH_OHM!r} ohm for 30 s (since t = 80 s)")
    assert (values["actuator_mismatch_steps"], values["actuator_following"]) == ("3", "False")
    command = loop.send(12)
    assert (command.mode, command.res_u_ohm) == (FL, loop.law(12))
    level, message, values = loop.diagnostics(12)
    assert (level, message, values["actuator_mismatch_steps"], values["actuator_following"]) == (
        OK, "ok", "3", "True")
    errors = [msg.x_m - c.x_ref_m for msg, c in zip(loop.sent, loop.commands, strict=True)]
    assert float(values["x_error_m"]) == errors[-1]
    assert float(values["x_error_abs_max_m"]) == max(abs(e) for e in errors)
    assert max(abs(e) for e in errors) == abs(errors[5])  # the held step 5, 25 m off

    # hold_on_invalid_status false: the law runs on a flagged state.
    [result] = loop.probe.set_parameters(NODE, {"hold_on_invalid_status": False})
    assert result.successful, result.reason
    command = loop.send(13, TetherState.STATUS_NEAR_STRAIGHT, "tension near yield")
    assert (command.mode, command.res_u_ohm) == (FL, loop.law(13))
    level, message, values = loop.diagnostics(13)
    assert (level, values["held_states"], values["holding"]) == (OK, "5", "False")

    # A negative max_hold_time_s is refused with the reason; the value stays.
    [result] = loop.probe.set_parameters(NODE, {"max_hold_time_s": -1.0})
    assert not result.successful
    assert "max_hold_time_s" in result.reason and "Min: 0.0" in result.reason, result.reason
    [value] = loop.probe.get_parameters(NODE, ["max_hold_time_s"])
    assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, MAX_HOLD_S)


def test_negative_max_hold_time_at_start_up_exits_2_with_the_reason(ros) -> None:
    process = ros.processes.start_node(NODE, extra=["-p", "max_hold_time_s:=-1.0"])
    assert process.popen.wait(START_TIMEOUT_S) == EXIT_CONFIG
    assert process.stderr().strip() == (
        "controller_node: invalid parameter at start-up: max_hold_time_s = -1.0 must be a number in "
        "[0, 1e+09] s")
