"""actuator_node: the potentiometer between the controller's command and the circuit.

For every accepted ResistanceCommand step k it runs
:meth:`edt_tether.actuator.Potentiometer.update` (range, lag, rate limit, quantization) over
the sim time since the previous accepted command, ``(k - k_prev) * control_period_s`` (one
period in lockstep, exactly the ``update(command, period)`` of simulate()), and publishes
ActuatorState step k with the command's stamp. The plant integrates with its
``res_u_applied_ohm``.

A command is refused, counted (``rejected_command_count`` in every later ActuatorState and
``rejected_commands`` / ``stale_commands`` on /diagnostics) and never applied when its Res_u is
NaN, inf, negative or above ``max_command_ohm``, its mode is not a MODE_* value, its reference
fields are not finite, its stamp is not its step's sim time, or its step is not newer than the
last accepted one (stale or duplicate) or jumps ahead by more than ``max_step_jump``. A refused
command produces no ActuatorState: the loop goes on with the next valid command, and the next
ActuatorState carries ``fault = FAULT_INVALID_COMMAND``.

``actuator: ideal`` (range [0, inf), no lag, no rate limit, no quantization) reproduces the
paper; ``potentiometer`` uses the ``potentiometer.*`` parameters. Changing them at run time
rebuilds the model with the wiper at the currently applied value (clamped to the new range).

Watchdog (:class:`edt_tether.actuator.CommandWatchdog`, evaluated in :meth:`ActuatorNode.tick`
after every spin, on the node's sim clock from /clock): armed by the first accepted command, it
trips once ``watchdog_timeout_s`` of sim time has passed since the last accepted command's step
(0 = off). While tripped, for every step k whose command is a whole period overdue (the clock
has reached k + 1; not k itself, whose state the controller may be answering) it publishes one
ActuatorState step k (stamp k * period) with ``fault = FAULT_WATCHDOG``, ``res_u_commanded_ohm`` the value it
drives toward and the applied value of ``Potentiometer.update(target, (k - k_u) * period)``,
``k_u`` the step of the previous update (the first safe update covers one period: until the
trip the wiper stood at the last applied value, which the plant integrated meanwhile). The
target is the applied value at the trip (``safe_behaviour: hold``) or ``safe_res_u_ohm``
(``ramp``: within range, lag, rate limit and quantization of the potentiometer; the ideal
actuator jumps there at once). /diagnostics: counter ``watchdog_trips``, value
``watchdog_active``, level WARN naming the watchdog while tripped (WARN, not ERROR: the actuator
does what it is designed to do, and the launcher ends a run on ERROR). The next accepted command
clears it; a command for a step not newer than the newest safe state is refused as stale.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

from edt_interfaces.msg import ActuatorState, ResistanceCommand
from std_msgs.msg import Header

from edt_tether.actuator import SAFE_BEHAVIOURS, ActuatorOutput, CommandWatchdog, Potentiometer
from edt_tether.contract import ACTUATOR_NODE
from edt_tether.model.errors import ParameterError
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    LOOP_PUB_QOS,
    RESISTANCE_COMMAND_TOPIC,
    FieldCheck,
    ManagedNode,
    StepSequence,
    Verdict,
    loop_codec,
    run_node,
    stamp_matches,
    to_stamp,
)
from edt_tether.nodes.params import (
    DIAGNOSTICS_SPEC,
    JOIN_SETTLE_SPEC,
    ConfigError,
    NodeParameters,
    ParamSpec,
    scenario_from_values,
)
from edt_tether.scenario import ACTUATORS, build_actuator

NODE_NAME = ACTUATOR_NODE
#: Scenario fields that are actuator parameters.
SCENARIO_FIELDS = ("actuator", "potentiometer", "from_res_u_ohm", "control_period_s")
_MODES = (ResistanceCommand.MODE_HOLD, ResistanceCommand.MODE_LINEAR,
          ResistanceCommand.MODE_FEEDBACK_LINEARIZATION, ResistanceCommand.MODE_HYBRID_LINEAR)
_COMMAND_FLOATS = ("res_u_ohm", "x_ref_m", "x_ref_dot_m_s")
_COMMAND_CHECK = FieldCheck(_COMMAND_FLOATS, ("res_u_ohm",))

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("actuator", str, "ideal: range [0, inf), no lag, rate limit or quantization (the "
              "paper); potentiometer: the potentiometer.* limits", choices=ACTUATORS),
    ParamSpec("potentiometer.min_ohm", float, "lowest resistance of the potentiometer", "ohm",
              0.0, 1.0e5),
    ParamSpec("potentiometer.max_ohm", float, "highest resistance of the potentiometer (> min_ohm)",
              "ohm", 1.0e-3, 1.0e6),
    ParamSpec("potentiometer.rate_limit_ohm_s", float, "largest slew rate of the wiper", "ohm/s",
              1.0e-6, 1.0e9),
    ParamSpec("potentiometer.time_constant_s", float, "first-order lag time constant (0: none)",
              "s", 0.0, 1.0e6),
    ParamSpec("potentiometer.quantization_ohm", float, "step of the reported resistance (0: none)",
              "ohm", 0.0, 1.0e3),
    ParamSpec("from_res_u_ohm", float, "wiper position at start (clamped to the range)", "ohm",
              0.0, 1.0e5, read_only=True),
    ParamSpec("control_period_s", float, "sim time per step (dt of an update = steps * period)",
              "s", 1.0e-3, 1.0e5, read_only=True),
    ParamSpec("max_command_ohm", float, "commands above this are refused as malformed", "ohm",
              1.0, 1.0e12),
    ParamSpec("max_step_jump", int, "largest accepted gap between consecutive command steps",
              low=1, high=1_000_000_000),
    ParamSpec("watchdog_timeout_s", float, "sim time without an accepted command after which the "
              "actuator goes to its safe behaviour (0: off)", "s", 0.0, 1.0e9),
    ParamSpec("safe_behaviour", str, "watchdog: hold the applied value, or ramp to safe_res_u_ohm "
              "within the potentiometer's rate limit", choices=SAFE_BEHAVIOURS),
    ParamSpec("safe_res_u_ohm", float, "watchdog ramp target (default: the Fig. 8 start "
              "equilibrium's Res_u)", "ohm", 0.0, 1.0e5),
    JOIN_SETTLE_SPEC,
    DIAGNOSTICS_SPEC,
)


class ActuatorNode(ManagedNode):
    """Wraps :class:`Potentiometer`; see the module docstring."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self._candidate: Any = None
        self.params = NodeParameters(self, SPECS, self._check, self._apply, ready=lambda: self.configured)

    def configure(self) -> None:
        self.params.validate_all()
        values = self.params.values
        scenario = self._candidate
        try:
            self._pot: Potentiometer = build_actuator(scenario, scenario.from_res_u_ohm)
        except ParameterError as error:
            raise ConfigError(f"{self.get_name()}: invalid parameters: {error}") from None
        self._period = scenario.control_period_s
        self._steps = StepSequence(values["max_step_jump"])
        self._watchdog = CommandWatchdog(values["watchdog_timeout_s"], self._period)
        #: Step of the last potentiometer update (command or safe state): dt of the next one.
        self._updated_step: int | None = None
        self._hold_ohm = self._pot.applied_ohm
        self._last_watchdog_warn = -math.inf
        self._next_watch_wall = -math.inf
        self._rejected = 0
        self._fault = ActuatorState.FAULT_NONE
        self.diagnostics.period_s = values["diagnostics_period_s"]
        self.diagnostics.set(watchdog_active=False)
        self._state_codec = loop_codec(ActuatorState)
        self._state_msg = self._state_codec.blank()
        self._state_pub = self.loop_writer = self.managed_publisher(ActuatorState, ACTUATOR_STATE_TOPIC,
                                                                    LOOP_PUB_QOS)
        # the first answer waits for the loop's next node (the plant) only: observers never delay it
        gated = self.join_gated(self._on_command, lambda msg: self._invalid_command(msg) is None,
                                values["join_settle_s"], self._state_pub, 1)
        self.loop_subscription(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, self.only_active(gated))
        self._report()
        self.get_logger().info(f"{scenario.actuator} actuator ready at {self._pot.applied_ohm:g} ohm")

    def _check(self, changes: dict[str, Any], values: dict[str, Any]) -> str | None:
        """Build the scenario's actuator settings from ``values``; the core's error is the reason."""
        try:
            scenario = scenario_from_values(values, SCENARIO_FIELDS)
        except ParameterError as error:
            return str(error)
        self._candidate = scenario
        return None

    def _apply(self, changes: dict[str, Any], values: dict[str, Any]) -> None:
        self._steps.max_jump = values["max_step_jump"]
        self.diagnostics.period_s = values["diagnostics_period_s"]
        if "watchdog_timeout_s" in changes:
            was_tripped = self._watchdog.tripped
            self._watchdog.set_timeout(values["watchdog_timeout_s"])
            if was_tripped and not self._watchdog.tripped:
                self.diagnostics.set(watchdog_active=False)
                self.get_logger().info("watchdog switched off while tripped: no more safe states")
        if "safe_behaviour" in changes:
            self._hold_ohm = self._pot.applied_ohm
        if any(name == "actuator" or name.startswith("potentiometer.") for name in changes):
            old = self._pot
            self._pot = build_actuator(self._candidate, old.applied_ohm)
            for counter in ("infeasible_count", "range_limited_count", "rate_limited_count"):
                setattr(self._pot, counter, getattr(old, counter))
            self._report()
            self.get_logger().info(f"actuator is now {self._candidate.actuator} at "
                                   f"{self._pot.applied_ohm:g} ohm")

    def _report(self) -> None:
        cfg = self._pot.config
        self.diagnostics.set(min_ohm=cfg.min_ohm, max_ohm=cfg.max_ohm,
                             rate_limit_ohm_s=cfg.rate_limit_ohm_s, applied_ohm=self._pot.applied_ohm,
                             infeasible_commands=self._pot.infeasible_count)

    def _refuse(self, what: str, reason: str) -> None:
        self._rejected += 1
        self._fault = ActuatorState.FAULT_INVALID_COMMAND
        self.reject(what, reason)

    def _invalid_command(self, msg: ResistanceCommand) -> str | None:
        """Why the fields of ``msg`` make it malformed; None if they do not."""
        reason = _COMMAND_CHECK(msg)
        if reason is None and msg.res_u_ohm > self.params.values["max_command_ohm"]:
            reason = f"res_u_ohm = {msg.res_u_ohm!r} is above max_command_ohm"
        if reason is None and msg.mode not in _MODES:
            reason = f"mode {msg.mode} is not a MODE_* value"
        if reason is None and not stamp_matches(msg.header.stamp, msg.step * self._period):
            reason = f"stamp does not match step {msg.step}"
        return reason

    def _on_command(self, msg: ResistanceCommand) -> None:
        reason = self._invalid_command(msg)
        if reason is not None:
            self._refuse("rejected_commands", reason)
            return
        if self._watchdog.answered(msg.step):
            self._refuse("stale_commands", f"step {msg.step} is not newer than the watchdog's safe "
                         f"state of step {self._watchdog.last_answered_step}")
            return
        previous = self._steps.last
        verdict = self._steps.check(msg.step)
        if not verdict.accepted:
            self._refuse(f"{verdict}_commands", f"step {msg.step} after {previous}")
            return
        steps = 1 if previous is None or verdict is Verdict.RESYNC else msg.step - self._updated_step
        out = self._pot.update(msg.res_u_ohm, steps * self._period)
        self._publish(msg.step, msg.header, msg.res_u_ohm, out, self._fault)
        self._fault = ActuatorState.FAULT_NONE
        outage_s = self._watchdog.accept(msg.step)
        if outage_s is not None:
            self.diagnostics.set(watchdog_active=False)
            self.get_logger().info(f"watchdog cleared by the command of step {msg.step}: {outage_s:g} s "
                                   f"of sim time since the previous command")

    def _publish(self, step: int, header: Any, commanded_ohm: float, out: ActuatorOutput,
                 fault: int) -> None:
        """ActuatorState ``step`` (``header`` copied) with the update's ``out``; diagnostics follow."""
        state = self._state_msg  # one record, refilled and encoded (plant_node._publish_state)
        state.res_u_commanded_ohm, state.res_u_applied_ohm = commanded_ohm, out.res_u_applied_ohm
        state.range_limited, state.rate_limited = out.range_limited, out.rate_limited
        state.step, state.fault, state.rejected_command_count = step, fault, self._rejected
        state.header = header
        self._state_pub.publish(self._state_codec.encode(state))
        self._updated_step = step
        self.diagnostics.put(step=step, applied_ohm=out.res_u_applied_ohm,
                             infeasible_commands=self._pot.infeasible_count,
                             range_limited_steps=self._pot.range_limited_count,
                             rate_limited_steps=self._pot.rate_limited_count,
                             rejected_command_count=self._rejected)

    #: Wall time between two looks at the sim clock by the watchdog (s). Sim time moves only when
    #: a /clock arrives (at most ``clock_max_rate_hz``, 100 Hz), so a look after every message
    #: (``Clock.now``: 3-6 % of the actuator's busy time in lockstep, py-spy) mostly saw the same
    #: time; the watchdog's decisions are taken on the same sim times, at most this much later.
    WATCH_PERIOD_S = 0.002

    def tick(self) -> None:
        if self.active and self._watchdog.armed:
            now = time.monotonic()
            if now >= self._next_watch_wall:
                self._next_watch_wall = now + self.WATCH_PERIOD_S
                self._watch(self.get_clock().now().nanoseconds * 1e-9)
        super().tick()

    def _watch(self, now_s: float) -> None:
        """Trip the watchdog if due at sim time ``now_s``; publish the safe states of new steps."""
        watchdog = self._watchdog
        was_tripped = watchdog.tripped
        due = watchdog.poll(now_s)
        if not watchdog.tripped:
            return
        values = self.params.values
        if not was_tripped:
            self._updated_step = max(self._updated_step, watchdog.trip_step - 1)
            self._hold_ohm = self._pot.applied_ohm
            self._last_watchdog_warn = -math.inf
            self.diagnostics.count("watchdog_trips")
            self.diagnostics.set(watchdog_active=True)
            self.get_logger().warning(self._watchdog_message())
        hold = values["safe_behaviour"] == "hold"
        target_ohm = self._hold_ohm if hold else values["safe_res_u_ohm"]
        for step in due:
            out = self._pot.update(target_ohm, (step - self._updated_step) * self._period)
            header = Header(stamp=to_stamp(step * self._period))
            self._publish(step, header, target_ohm, out, ActuatorState.FAULT_WATCHDOG)
            self.diagnostics.count("watchdog_states")
        now = time.monotonic()
        # Diagnostics.warn holds WARN for a few heartbeats: renew it while tripped
        if now - self._last_watchdog_warn >= self.diagnostics.period_s:
            self._last_watchdog_warn = now
            self.diagnostics.warn(self._watchdog_message())

    def _watchdog_message(self) -> str:
        values = self.params.values
        target = (f"hold at {self._hold_ohm:g} ohm" if values["safe_behaviour"] == "hold"
                  else f"ramp to {values['safe_res_u_ohm']:g} ohm")
        watchdog = self._watchdog
        return (f"watchdog: no valid command since t = {watchdog.last_command_time_s:g} s (step "
                f"{watchdog.last_command_step}), watchdog_timeout_s = {watchdog.timeout_s:g} s: {target}")


def main(argv: list[str] | None = None) -> int:
    return run_node(ActuatorNode, NODE_NAME, argv)


if __name__ == "__main__":
    sys.exit(main())
