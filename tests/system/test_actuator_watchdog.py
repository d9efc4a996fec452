"""The actuator's watchdog over DDS: safe states in sim time, diagnostics, clearing (issue 5).

The actuator runs alone; the test plays plant and controller: it publishes /clock (best effort,
as the plant) and ResistanceCommands (loop QoS). Before each next clock value it waits until the
actuator's /diagnostics stamp (its sim clock) shows the previous one, so no clock value is lost
on the best-effort topic. Potentiometer: 0.1 ohm/s, period 10 s, so a rate-limited step moves
the wiper by exactly 1 ohm; watchdog 50 s; the commands stop after step 4 (t = 40 s).
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from edt_interfaces.msg import ActuatorState, ResistanceCommand
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    CLOCK_QOS,
    CLOCK_TOPIC,
    DIAGNOSTICS_QOS,
    DIAGNOSTICS_TOPIC,
    RESISTANCE_COMMAND_TOPIC,
    to_stamp,
)
from rosgraph_msgs.msg import Clock
from system_harness import START_TIMEOUT_S, wait_until

PERIOD_S = 10.0
RATE_OHM_S = 0.1
TIMEOUT_S = 50.0
START_OHM = 10.0
SAFE_OHM = 20.0
LAST_COMMAND_STEP = 4
#: 40 s + 50 s = 90 s: the clock step at which the watchdog trips ...
TRIP_STEP = 9
#: ... and the first safe state: step 8, whose command is a whole period late by then.
FIRST_SAFE_STEP = 8
WAIT_S = 10.0
WARN = "1"
NODE = "actuator_node"


class ActuatorBench:
    """The actuator node and the probe standing in for its plant and controller."""

    def __init__(self, ros, parameters: dict[str, object]) -> None:
        arguments = {"actuator": "potentiometer", "potentiometer.rate_limit_ohm_s": RATE_OHM_S,
                     "watchdog_timeout_s": TIMEOUT_S, "diagnostics_period_s": 0.1, **parameters}
        extra = [item for name, value in arguments.items() for item in ("-p", f"{name}:={value}")]
        self.ros = ros
        self.node = ros.processes.start_node(NODE, extra=extra)
        self.probe = ros.probe()
        self.states = self.probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)
        self.diagnostics = self.probe.watch_diagnostics()
        self.sim_time_ns = -1
        self.probe.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics,
                                            DIAGNOSTICS_QOS)
        self._commands = self.probe.publisher(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
        self._clock = self.probe.publisher(CLOCK_TOPIC, Clock, CLOCK_QOS)
        wait_until(lambda: self._commands.get_subscription_count() >= 1
                   and self._clock.get_subscription_count() >= 1 and self.sim_time_ns >= 0,
                   START_TIMEOUT_S, "the actuator's command and /clock subscriptions", ros.processes)

    def _on_diagnostics(self, array: DiagnosticArray) -> None:
        if any(status.name == NODE for status in array.status):
            self.sim_time_ns = array.header.stamp.sec * 1_000_000_000 + array.header.stamp.nanosec

    def clock_to(self, step: int) -> None:
        """Publish /clock = step's time until the actuator's sim clock shows it."""
        target_ns = round(step * PERIOD_S * 1e9)
        deadline = time.monotonic() + WAIT_S
        while self.sim_time_ns < target_ns:
            assert time.monotonic() < deadline, f"the actuator's clock did not reach step {step}"
            self._clock.publish(Clock(clock=to_stamp(step * PERIOD_S)))
            time.sleep(0.02)

    def command(self, step: int, res_u_ohm: float) -> None:
        msg = ResistanceCommand(res_u_ohm=res_u_ohm, mode=ResistanceCommand.MODE_LINEAR, step=step)
        msg.header.stamp = to_stamp(step * PERIOD_S)
        self._commands.publish(msg)

    def wait_states(self, count: int) -> None:
        wait_until(lambda: len(self.states) >= count, WAIT_S, f"{count} actuator states", self.ros.processes)

    def wait_diagnostics(self, expected: dict[str, str]) -> dict[str, str]:
        wait_until(lambda: all(self.diagnostics.get(NODE, {}).get(k) == v for k, v in expected.items()),
                   WAIT_S, f"{expected} on /diagnostics", self.ros.processes)
        return self.diagnostics[NODE]

    def commands_then_silence(self, res_u_ohm: float) -> None:
        """Commands for steps 0..4, then /clock alone up to step 8: no state, not tripped."""
        for step in range(LAST_COMMAND_STEP + 1):
            self.clock_to(step)
            self.command(step, res_u_ohm)
            self.wait_states(step + 1)
        for step in range(LAST_COMMAND_STEP + 1, TRIP_STEP):
            self.clock_to(step)
        time.sleep(0.3)
        assert [m.step for m in self.states] == list(range(LAST_COMMAND_STEP + 1))
        assert self.diagnostics[NODE]["watchdog_active"] == "False"
        assert "watchdog_trips" not in self.diagnostics[NODE]


def test_watchdog_ramps_within_the_rate_limit_and_a_command_clears_it(ros) -> None:
    bench = ActuatorBench(ros, {"safe_behaviour": "ramp", "safe_res_u_ohm": SAFE_OHM,
                                "potentiometer.time_constant_s": 0.0, "potentiometer.quantization_ohm": 0.0})
    bench.commands_then_silence(START_OHM)
    assert [m.res_u_applied_ohm for m in bench.states] == [START_OHM] * 5
    for step in (9, 10, 11, 12, 15, 16, 17, 18, 19, 20):  # 12 -> 15: the clock jumps 3 steps
        bench.clock_to(step)
    bench.wait_states(5 + 12)
    safe = bench.states[5:]
    assert [m.step for m in safe] == list(range(FIRST_SAFE_STEP, 20))
    assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in safe] == [
        (10 * step, 0) for step in range(FIRST_SAFE_STEP, 20)]
    assert {(m.fault, m.res_u_commanded_ohm, m.rejected_command_count) for m in safe} == {
        (ActuatorState.FAULT_WATCHDOG, SAFE_OHM, 0)}
    # from the trip on, one rate-limited period per step: 1 ohm, until 20 ohm at step 17
    ramp_ohm_per_step = RATE_OHM_S * PERIOD_S
    expected = [min(START_OHM + (step - (FIRST_SAFE_STEP - 1)) * ramp_ohm_per_step, SAFE_OHM)
                for step in range(FIRST_SAFE_STEP, 20)]
    assert expected[:3] == [11.0, 12.0, 13.0] and expected[-3:] == [20.0] * 3
    assert [m.res_u_applied_ohm for m in safe] == expected
    assert [m.rate_limited for m in safe] == [True] * 9 + [False] * 3
    status = bench.wait_diagnostics({"watchdog_trips": "1", "watchdog_states": "12", "applied_ohm": "20.0"})
    assert (status["level"], status["watchdog_active"]) == (WARN, "True")
    assert status["message"] == ("watchdog: no valid command since t = 40 s (step 4), "
                                 "watchdog_timeout_s = 50 s: ramp to 20 ohm")

    # the controller is back: its command for step 20, the step the clock has just reached (the
    # watchdog answers a step only once its command is a whole period late, so it does not
    # beat a controller that answers the state of the current step)
    bench.command(20, 15.0)
    bench.wait_states(18)
    resumed = bench.states[-1]
    assert (resumed.step, resumed.fault, resumed.res_u_commanded_ohm, resumed.res_u_applied_ohm) == (
        20, ActuatorState.FAULT_NONE, 15.0, 19.0)
    bench.wait_diagnostics({"watchdog_active": "False", "step": "20"})
    # a command for a step that already has an actuator state is refused, counted, not applied
    bench.command(19, 15.0)
    status = bench.wait_diagnostics({"stale_commands": "1"})
    bench.clock_to(24)  # another 40 s: below the timeout since step 20, no safe state
    time.sleep(0.3)
    assert len(bench.states) == 18
    assert (status["watchdog_trips"], status["applied_ohm"]) == ("1", "19.0")
    assert bench.node.alive()


def test_watchdog_hold_keeps_the_applied_value_and_can_be_switched_off(ros) -> None:
    # default lag (1 s) and quantization (0.1 ohm): hold must keep the reported value exactly
    bench = ActuatorBench(ros, {"safe_behaviour": "hold"})
    bench.commands_then_silence(30.0)
    driven = [m.res_u_applied_ohm for m in bench.states]
    assert all(math.isclose(v, START_OHM + n, abs_tol=1e-9) for n, v in enumerate(driven, start=1))
    for step in (9, 10, 11):
        bench.clock_to(step)
    bench.wait_states(8)
    held = bench.states[5:]
    assert [m.step for m in held] == [8, 9, 10]
    assert [(m.fault, m.res_u_commanded_ohm, m.res_u_applied_ohm) for m in held] == [
        (ActuatorState.FAULT_WATCHDOG, driven[-1], driven[-1])] * 3
    status = bench.wait_diagnostics({"watchdog_trips": "1", "watchdog_active": "True"})
    assert status["message"].endswith(f"watchdog_timeout_s = 50 s: hold at {driven[-1]:g} ohm")

    # step 7 is newer than the last command but the plant is past it (safe state 10): stale
    bench.command(7, 30.0)
    bench.wait_diagnostics({"stale_commands": "1"})
    bench.command(11, 30.0)
    bench.wait_states(9)
    resumed = bench.states[-1]
    assert (resumed.step, resumed.fault, resumed.rejected_command_count) == (
        11, ActuatorState.FAULT_INVALID_COMMAND, 1)
    assert math.isclose(resumed.res_u_applied_ohm, driven[-1] + 1.0, abs_tol=1e-9)
    bench.wait_diagnostics({"watchdog_active": "False"})

    [negative] = bench.probe.set_parameters(NODE, {"watchdog_timeout_s": -1.0})
    assert not negative.successful
    assert "watchdog_timeout_s" in negative.reason and "Min: 0.0" in negative.reason
    [unknown] = bench.probe.set_parameters(NODE, {"safe_behaviour": "brake"})
    assert not unknown.successful
    assert unknown.reason == "safe_behaviour = 'brake' must be one of 'hold', 'ramp'"
    [off] = bench.probe.set_parameters(NODE, {"watchdog_timeout_s": 0.0})
    assert off.successful, off.reason
    bench.clock_to(100)  # 880 s after the last command: off, so no safe state
    time.sleep(0.3)
    assert len(bench.states) == 9
    status = bench.diagnostics[NODE]
    assert (status["watchdog_trips"], status["watchdog_active"]) == ("1", "False")
    [value] = bench.probe.get_parameters(NODE, ["watchdog_timeout_s"])
    assert value.double_value == 0.0
