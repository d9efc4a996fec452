"""Bad messages are refused, counted and never applied; no node dies of one (issue 3).

- The actuator alone, driven by the test: a NaN, an inf and a negative command between two
  valid ones produce no ActuatorState, the applied resistance follows only the valid ones,
  and the next ActuatorState and /diagnostics count the three refusals.
- The whole loop in lockstep while the test injects NaN / inf / negative fields on all three
  loop topics (TetherState to the controller, ResistanceCommand to the actuator,
  ActuatorState to the plant), each with the current step and a matching stamp so that only
  the field check can stop it: the trajectory is still exactly the offline one, each node
  counts exactly what it was sent, and each is alive and answering a service call afterwards.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    to_stamp,
)
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from rcl_interfaces.msg import ParameterType
from rclpy.serialization import serialize_message
from system_harness import START_TIMEOUT_S, start_loop, wait_for_step, wait_until

PERIOD_S = 10.0
#: A 1,101-step maneuver (fl, 10 -> 50 ohm in 10,000 s, 1,000 s settle).
SHORT_SCENARIO = Scenario(maneuver_time_s=10000.0, duration_s=11000.0)
GARBAGE_FRAME = "garbage"
#: Injected once the loop has reached this step.
INJECT_AT_STEP = 50


def _command(step: int, res_u_ohm: float, frame_id: str = "orbital") -> ResistanceCommand:
    msg = ResistanceCommand(res_u_ohm=res_u_ohm, mode=ResistanceCommand.MODE_FEEDBACK_LINEARIZATION,
                            x_ref_m=-2000.0, x_ref_dot_m_s=0.0, step=step)
    msg.header.stamp = to_stamp(step * PERIOD_S)
    msg.header.frame_id = frame_id
    return msg


def _diagnostic(diagnostics: dict[str, dict[str, str]], node: str, key: str) -> int | None:
    try:
        return int(diagnostics[node][key])
    except (KeyError, ValueError):
        return None


def _actuator_alone(ros) -> tuple[list, dict, object]:
    """The actuator started alone, with the test's ActuatorState record, /diagnostics and a
    command publisher it has matched; step 1 (20 ohm) already applied."""
    ros.processes.start_node("actuator_node")
    probe = ros.probe()
    states = probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)
    diagnostics = probe.watch_diagnostics()
    commands = probe.publisher(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
    wait_until(lambda: commands.get_subscription_count() >= 1, START_TIMEOUT_S, "the actuator's subscription",
               ros.processes)
    commands.publish(_command(1, 20.0))
    wait_until(lambda: len(states) >= 1, 10.0, "the ActuatorState of step 1")
    return states, diagnostics, commands


def test_actuator_refuses_nan_inf_and_negative_commands(ros) -> None:
    states, diagnostics, commands = _actuator_alone(ros)
    for step, bad_ohm in ((2, math.nan), (3, math.inf), (4, -5.0)):
        commands.publish(_command(step, bad_ohm))
    commands.publish(_command(5, 30.0))
    wait_until(lambda: len(states) >= 2, 10.0, "the ActuatorState of step 5")
    # Counters and value may come in separate /diagnostics updates: wait for both.
    wait_until(lambda: _diagnostic(diagnostics, "actuator_node", "rejected_commands") == 3
               and diagnostics["actuator_node"].get("applied_ohm") == "30.0", 10.0,
               "rejected_commands = 3 and applied_ohm = 30.0 on /diagnostics")

    assert [s.step for s in states] == [1, 5]
    first, second = states
    # The ideal actuator applies a valid command as it is; the refused ones left no trace.
    assert (first.res_u_applied_ohm, first.rejected_command_count, first.fault) == (
        20.0, 0, ActuatorState.FAULT_NONE)
    assert (second.res_u_applied_ohm, second.res_u_commanded_ohm) == (30.0, 30.0)
    assert second.rejected_command_count == 3
    assert second.fault == ActuatorState.FAULT_INVALID_COMMAND


def test_actuator_counts_and_drops_bytes_that_are_not_a_command(ros) -> None:
    """The loop subscriptions take CDR bytes (protocol.cdr): bytes of another encapsulation, cut
    short or with a string that is not UTF-8 are counted ``undecodable_messages`` and dropped;
    the commands around them are applied as usual."""
    states, diagnostics, commands = _actuator_alone(ros)
    valid = serialize_message(_command(2, 25.0, frame_id="\u00e9"))
    not_utf8 = bytearray(valid)
    not_utf8[16] = 0xFF  # the first byte of the frame_id (after encapsulation, stamp and length)
    for junk in (b"\x00\x00" + valid[2:], valid[:30], bytes(not_utf8)):
        commands.publish(junk)
    commands.publish(_command(2, 30.0))
    wait_until(lambda: len(states) >= 2, 10.0, "the ActuatorState of step 2")
    wait_until(lambda: _diagnostic(diagnostics, "actuator_node", "undecodable_messages") == 3, 10.0,
               "undecodable_messages = 3 on /diagnostics")
    assert [(s.step, s.res_u_applied_ohm) for s in states] == [(1, 20.0), (2, 30.0)]


@pytest.fixture(scope="module")
def short_offline():
    return simulate(SHORT_SCENARIO)


def _garbage(latest: TetherState) -> tuple[list[TetherState], list[ResistanceCommand], list[ActuatorState]]:
    """Three bad messages per loop topic, each plausible but for one field, at the live step."""
    states = []
    for field, value in (("x_m", math.nan), ("y_dot_m_s", math.inf), ("res_total_ohm", -1.0)):
        msg = TetherState(x_m=latest.x_m, y_m=latest.y_m, x_dot_m_s=latest.x_dot_m_s,
                          y_dot_m_s=latest.y_dot_m_s, tension_n=latest.tension_n,
                          current_a=latest.current_a, emf_v=latest.emf_v, alpha_rad=latest.alpha_rad,
                          radius_of_curvature_m=latest.radius_of_curvature_m,
                          res_total_ohm=latest.res_total_ohm, res_u_ohm=latest.res_u_ohm,
                          step=latest.step + 1)
        setattr(msg, field, value)
        msg.header.stamp = to_stamp((latest.step + 1) * PERIOD_S)
        msg.header.frame_id = GARBAGE_FRAME
        states.append(msg)
    commands = [_command(latest.step + 1, value, GARBAGE_FRAME) for value in (math.nan, -math.inf, -5.0)]
    actuator_states = []
    for commanded, applied in ((math.nan, 20.0), (20.0, math.inf), (20.0, -3.0)):
        msg = ActuatorState(res_u_commanded_ohm=commanded, res_u_applied_ohm=applied, step=latest.step)
        msg.header.stamp = to_stamp(latest.step * PERIOD_S)
        msg.header.frame_id = GARBAGE_FRAME
        actuator_states.append(msg)
    return states, commands, actuator_states


def test_loop_survives_malformed_messages_and_keeps_the_offline_trajectory(ros, short_offline) -> None:
    loop = start_loop(ros, SHORT_SCENARIO)
    publishers = [loop.probe.publisher(topic, msg_type) for topic, msg_type in (
        (TETHER_STATE_TOPIC, TetherState), (RESISTANCE_COMMAND_TOPIC, ResistanceCommand),
        (ACTUATOR_STATE_TOPIC, ActuatorState))]
    final_step = len(short_offline.time_s) - 1

    def real(messages: list) -> list:
        return [m for m in messages if m.header.frame_id != GARBAGE_FRAME]

    wait_until(lambda: any(m.step >= INJECT_AT_STEP for m in real(loop.states)), 2 * START_TIMEOUT_S,
               f"step {INJECT_AT_STEP}", ros.processes)
    latest = real(loop.states)[-1]
    assert latest.step < final_step, "the loop finished before the injection: make the scenario longer"
    for publisher, messages in zip(publishers, _garbage(latest), strict=True):
        for msg in messages:
            publisher.publish(msg)
    wait_until(lambda: any(m.step == final_step for m in real(loop.actuator_states)), 60.0,
               f"the actuator state of the last step {final_step}", ros.processes)
    expected = {("controller_node", "rejected_states"): 3, ("actuator_node", "rejected_commands"): 3,
                ("plant_node", "rejected_actuator_states"): 3}
    wait_until(lambda: all(_diagnostic(loop.diagnostics, node, key) == count
                           for (node, key), count in expected.items()), 10.0,
               f"the rejection counters {expected} on /diagnostics", ros.processes)
    wait_until(lambda: loop.diagnostics["plant_node"].get("phase") == "finished", 10.0,
               "the plant's phase 'finished' on /diagnostics", ros.processes)
    wait_for_step(loop.states, final_step, f"the probe's state {final_step}", ros.processes)

    states = real(loop.states)
    assert [m.step for m in states] == list(range(final_step + 1))
    got = np.array([[m.x_m, m.x_dot_m_s, m.y_m, m.y_dot_m_s] for m in states])
    assert np.abs(got[:, [0, 2]] - short_offline.state_array[:, [0, 2]]).max() <= 1.0e-6
    applied = [m.res_u_applied_ohm for m in real(loop.actuator_states)]
    assert all(math.isfinite(v) and v >= 0.0 for v in applied)
    assert np.allclose(applied, short_offline.res_u_applied_ohm, rtol=0.0, atol=1e-9)
    last = real(loop.actuator_states)[-1]
    assert last.rejected_command_count == 3
    assert _diagnostic(loop.diagnostics, "controller_node", "callback_errors") is None
    assert _diagnostic(loop.diagnostics, "plant_node", "callback_errors") is None
    assert _diagnostic(loop.diagnostics, "actuator_node", "callback_errors") is None

    for node in loop.nodes:
        assert node.alive(), f"{node.name} exited with {node.popen.returncode}"
        [value] = loop.probe.get_parameters(node.name, ["control_period_s"])
        assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, PERIOD_S)
