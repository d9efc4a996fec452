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
"""

from __future__ import annotations

import sys
from typing import Any

from edt_interfaces.msg import ActuatorState, ResistanceCommand

from edt_tether.actuator import Potentiometer
from edt_tether.model.errors import ParameterError
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    LOOP_PUB_QOS,
    LOOP_SUB_QOS,
    RESISTANCE_COMMAND_TOPIC,
    EdtNode,
    StepSequence,
    bad_fields,
    run_node,
    stamp_matches,
)
from edt_tether.nodes.params import (
    DIAGNOSTICS_SPEC,
    ConfigError,
    NodeParameters,
    ParamSpec,
    scenario_from_values,
)
from edt_tether.scenario import ACTUATORS, build_actuator

NODE_NAME = "actuator_node"
#: Scenario fields that are actuator parameters.
SCENARIO_FIELDS = ("actuator", "potentiometer", "from_res_u_ohm", "control_period_s")
_MODES = (ResistanceCommand.MODE_HOLD, ResistanceCommand.MODE_LINEAR,
          ResistanceCommand.MODE_FEEDBACK_LINEARIZATION, ResistanceCommand.MODE_HYBRID_LINEAR)
_COMMAND_FLOATS = ("res_u_ohm", "x_ref_m", "x_ref_dot_m_s")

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
    DIAGNOSTICS_SPEC,
)


class ActuatorNode(EdtNode):
    """Wraps :class:`Potentiometer`; see the module docstring."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self._candidate: Any = None
        self.params = NodeParameters(self, SPECS, self._check, self._apply)
        values = self.params.values
        scenario = self._candidate
        try:
            self._pot: Potentiometer = build_actuator(scenario, scenario.from_res_u_ohm)
        except ParameterError as error:
            raise ConfigError(f"{NODE_NAME}: invalid parameters at start-up: {error}") from None
        self._period = scenario.control_period_s
        self._steps = StepSequence(values["max_step_jump"])
        self._rejected = 0
        self._fault = ActuatorState.FAULT_NONE
        self.diagnostics.period_s = values["diagnostics_period_s"]
        self._state_pub = self.create_publisher(ActuatorState, ACTUATOR_STATE_TOPIC, LOOP_PUB_QOS)
        self.create_subscription(ResistanceCommand, RESISTANCE_COMMAND_TOPIC,
                                 self.guard(self._on_command), LOOP_SUB_QOS)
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

    def _on_command(self, msg: ResistanceCommand) -> None:
        reason = bad_fields(msg, _COMMAND_FLOATS, non_negative=("res_u_ohm",))
        if reason is None and msg.res_u_ohm > self.params.values["max_command_ohm"]:
            reason = f"res_u_ohm = {msg.res_u_ohm!r} is above max_command_ohm"
        if reason is None and msg.mode not in _MODES:
            reason = f"mode {msg.mode} is not a MODE_* value"
        if reason is None and not stamp_matches(msg.header.stamp, msg.step * self._period):
            reason = f"stamp does not match step {msg.step}"
        if reason is not None:
            self._refuse("rejected_commands", reason)
            return
        previous = self._steps.last
        verdict = self._steps.check(msg.step)
        if verdict in ("stale", "jump"):
            self._refuse(f"{verdict}_commands", f"step {msg.step} after {previous}")
            return
        steps = 1 if previous is None or verdict == "resync" else msg.step - previous
        out = self._pot.update(msg.res_u_ohm, steps * self._period)
        state = ActuatorState(res_u_commanded_ohm=msg.res_u_ohm, res_u_applied_ohm=out.res_u_applied_ohm,
                              range_limited=out.range_limited, rate_limited=out.rate_limited,
                              step=msg.step, fault=self._fault, rejected_command_count=self._rejected)
        state.header = msg.header
        self._state_pub.publish(state)
        self._fault = ActuatorState.FAULT_NONE
        self.diagnostics.set(step=msg.step, applied_ohm=out.res_u_applied_ohm,
                             infeasible_commands=self._pot.infeasible_count,
                             range_limited_steps=self._pot.range_limited_count,
                             rate_limited_steps=self._pot.rate_limited_count,
                             rejected_command_count=self._rejected)


def main(argv: list[str] | None = None) -> int:
    return run_node(ActuatorNode, NODE_NAME, argv)


if __name__ == "__main__":
    sys.exit(main())
