"""/diagnostics levels of a node started alone change when a fault is injected (issue 4).

- actuator_node: OK heartbeats while idle (several statuses arrive with nothing happening);
  one NaN command -> WARN naming ``res_u_ohm``, ``rejected_commands`` 1 and ``last_error``;
  after the warning's hold time, OK again with the counter kept.
- controller_node: a NaN state -> WARN, ``rejected_states`` 1; a valid state at the start
  equilibrium, then one 100 km away -> ERROR with simulate()'s divergence words; a further
  NaN state is counted but cannot lower the ERROR to a WARN.

Both nodes run with ``diagnostics_period_s`` 0.2 s so that the hold (5 periods) is short.
"""

from __future__ import annotations

import math
import threading

from diagnostic_msgs.msg import DiagnosticArray
from edt_interfaces.msg import ResistanceCommand, TetherState
from edt_tether.nodes.common import (
    DIAGNOSTICS_QOS,
    DIAGNOSTICS_TOPIC,
    LOOP_QOS,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    to_stamp,
)
from edt_tether.scenario import Scenario, build
from system_harness import (
    ERROR_LEVEL,
    OK_LEVEL,
    START_TIMEOUT_S,
    WARN_LEVEL,
    RosTestBed,
    diagnostic_level,
    wait_until,
)

PERIOD_S = 10.0
DIAGNOSTICS_PERIOD_ARGS = ("-p", "diagnostics_period_s:=0.2")
#: Statuses in a row that an idle node must publish (heartbeats, nothing changed).
HEARTBEATS = 3
OK, WARN, ERROR = OK_LEVEL, WARN_LEVEL, ERROR_LEVEL
WAIT_S = 15.0


class StatusLog:
    """Every DiagnosticStatus of one node, in arrival order, with level as int and values as dict."""

    def __init__(self, bed: RosTestBed, node_name: str) -> None:
        self.probe = bed.probe()
        self.node_name = node_name
        self.statuses: list[tuple[int, str, dict[str, str]]] = []
        self._lock = threading.Lock()
        self.probe.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_array,
                                            DIAGNOSTICS_QOS)

    def _on_array(self, array: DiagnosticArray) -> None:
        for status in array.status:
            if status.name == self.node_name:
                with self._lock:
                    self.statuses.append((diagnostic_level(status.level), status.message,
                                          {kv.key: kv.value for kv in status.values}))

    def wait_for(self, bed: RosTestBed, what: str, predicate, after: int = 0) -> int:
        """Index of the first status from ``after`` on for which ``predicate(level, message, values)``."""
        found: list[int] = []

        def seen() -> bool:
            with self._lock:
                found.extend(i for i in range(after, len(self.statuses)) if predicate(*self.statuses[i]))
            return bool(found)

        wait_until(seen, WAIT_S, f"{self.node_name} /diagnostics: {what}", bed.processes)
        return found[0]

    def __getitem__(self, index: int) -> tuple[int, str, dict[str, str]]:
        with self._lock:
            return self.statuses[index]


def _publisher_matched(bed: RosTestBed, log: StatusLog, topic: str, msg_type: type):
    publisher = log.probe.publisher(topic, msg_type, LOOP_QOS)
    wait_until(lambda: publisher.get_subscription_count() >= 1, START_TIMEOUT_S,
               f"{log.node_name}'s subscription to {topic}", bed.processes)
    return publisher


def _state(step: int, x_m: float, y_m: float) -> TetherState:
    msg = TetherState(x_m=x_m, y_m=y_m, step=step, tension_n=0.1, current_a=0.5, res_total_ohm=53.6,
                      res_u_ohm=10.0, radius_of_curvature_m=1.0e5, alpha_rad=0.02)
    msg.header.stamp = to_stamp(step * PERIOD_S)
    return msg


def test_actuator_node_ok_heartbeat_then_warn_on_a_nan_command_then_ok(ros) -> None:
    log = StatusLog(ros, "actuator_node")
    ros.processes.start_node("actuator_node", extra=DIAGNOSTICS_PERIOD_ARGS)
    first = log.wait_for(ros, "an OK status", lambda level, message, values: level == OK)
    # Idle, nothing changes: statuses keep coming (the heartbeat), all OK with nothing refused.
    log.wait_for(ros, f"{HEARTBEATS} statuses", lambda *status: True, after=first + HEARTBEATS - 1)
    for level, message, values in (log[i] for i in range(first, first + HEARTBEATS)):
        assert (level, message, values.get("rejected_commands", "0")) == (OK, "ok", "0")

    commands = _publisher_matched(ros, log, RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
    bad = ResistanceCommand(res_u_ohm=math.nan, mode=ResistanceCommand.MODE_FEEDBACK_LINEARIZATION, step=0)
    bad.header.stamp = to_stamp(0.0)
    mark = len(log.statuses)
    commands.publish(bad)
    warned = log.wait_for(ros, "a WARN", lambda level, message, values: level != OK, after=mark)
    level, message, values = log[warned]
    assert level == WARN
    assert message == "rejected_commands: res_u_ohm = nan is not finite"
    assert values["last_error"] == message
    assert values["rejected_commands"] == "1"

    recovered = log.wait_for(ros, "OK again after the hold", lambda level, message, values: level == OK,
                             after=warned)
    level, message, values = log[recovered]
    assert (message, values["rejected_commands"]) == ("ok", "1")
    # The reason stays readable after the level went back to OK.
    assert values["last_error"] == "rejected_commands: res_u_ohm = nan is not finite"


def test_controller_node_warn_on_a_nan_state_and_error_on_divergence(ros) -> None:
    setup = build(Scenario())  # the controller's package defaults: Fig. 8, 10 -> 50 ohm, quadrant 3
    start, target = setup.start, setup.target
    log = StatusLog(ros, "controller_node")
    ros.processes.start_node("controller_node", extra=DIAGNOSTICS_PERIOD_ARGS)
    log.wait_for(ros, "an OK status", lambda level, message, values: level == OK)
    states = _publisher_matched(ros, log, TETHER_STATE_TOPIC, TetherState)
    # The actuator's place: the controller answers its first valid state only once its command
    # writer has a reader (the NaN state is refused without one).
    commands = log.probe.record(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)

    mark = len(log.statuses)
    states.publish(_state(0, math.nan, start.y_m))
    warned = log.wait_for(ros, "a WARN", lambda level, message, values: level != OK, after=mark)
    level, message, values = log[warned]
    assert (level, message) == (WARN, "rejected_states: x_m = nan is not finite")
    assert values["rejected_states"] == "1"

    mark = len(log.statuses)
    states.publish(_state(0, start.x_m, start.y_m))
    far_x_m = start.x_m - 1.0e5
    states.publish(_state(1, far_x_m, start.y_m))
    failed = log.wait_for(ros, "an ERROR", lambda level, message, values: level == ERROR, after=mark)
    level, message, values = log[failed]
    limit_m = 3000.0 + math.hypot(start.x_m - target.x_m, start.y_m - target.y_m)
    assert message == (f"diverged: A is more than {limit_m:.0f} m from the target equilibrium at "
                       f"t = {PERIOD_S:g} s")
    assert values["last_step"] == "0"  # the far state got no command
    wait_until(lambda: bool(commands), 5.0, "the command of step 0", ros.processes)
    assert [c.step for c in commands] == [0]

    mark = len(log.statuses)
    states.publish(_state(2, math.nan, start.y_m))
    counted = log.wait_for(ros, "rejected_states = 2",
                           lambda level, message, values: values.get("rejected_states") == "2", after=mark)
    level, message, values = log[counted]
    assert level == ERROR
    assert message.startswith("diverged: ")
    assert values["last_error"] == "rejected_states: x_m = nan is not finite"
