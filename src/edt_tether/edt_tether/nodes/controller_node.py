"""controller_node: the linear / feedback-linearization / hybrid / scheduled law on edt/tether_state.

For every accepted TetherState step k it publishes ResistanceCommand step k, computed by the
law of :func:`edt_tether.scenario.build_controller` at t_k = k * control_period_s (the time
simulate() uses, not the rounded stamp), through simulate()'s phases 1 and 2 (the divergence
rule, then the law: :class:`edt_tether.loop.ControlPhase`); a divergence or a model error stops
the commands and is reported on /diagnostics in simulate()'s words, until a new maneuver is
set. Law installation (:mod:`edt_tether.protocol.laws`), goal verdicts
(:mod:`edt_tether.protocol.goals`) and the monitors (:mod:`edt_tether.protocol.monitors`) are
ROS-free; this file wires them to parameters, the action server and /diagnostics.

A law may ask for Res_u < 0 (more conductance than exists). The node publishes 0 ohm, the
physical floor, instead: the actuator refuses negative commands as malformed, and clamping
at 0 before clamping to the actuator range [min, max] (min >= 0) is what the actuator model
does with the raw value, so the trajectory is unchanged. Such commands are counted
(``infeasible_commands``) and the raw minimum is reported (``res_u_law_min_ohm``).

Switching at run time
- parameters: a change of ``to_res_u_ohm`` or ``to_quadrant`` starts a new maneuver from the
  current target equilibrium at the next state's time; a change of the law's settings
  (``controller``, gains, poles, ``maneuver_time_s``, ...) rebuilds the law for the maneuver
  in progress (same start and start time). The new target is solved and the law built inside
  the parameter callback, so an infeasible target or bad poles are rejected with the reason.
- the ``/maneuver`` action (edt_interfaces/action/Maneuver): a goal sets those parameters and
  always starts a new maneuver; feedback every ``feedback_every_steps`` states; the goal ends
  once the reference has reached its end plus ``goal_settle_time_s``, succeeding when A is
  within ``convergence_x_tolerance_m`` (x) and ``convergence_y_bound_m`` (y) of the target.
  The execute coroutine only awaits a future that the state callback completes, so it never
  blocks the step loop. A new goal or a parameter retarget aborts the active goal; a cancel
  stops the tracking, and the law keeps the new target.

Holds on a state outside the model's validity (docs/ros.md, "Controller holds and actuator check")
- A state that passes every check (finite fields, stamp, step sequence) but has status
  NEAR_STRAIGHT, NEAR_ZERO_CURRENT or FAULT is not given to the law (``hold_on_invalid_status``,
  default true): the node publishes its ResistanceCommand with ``MODE_HOLD``, the res_u_ohm,
  x_ref_m and x_ref_dot_m_s of the last command it published (before any: the start
  equilibrium's Res_u and x, 0 m/s), counts ``held_states``, sets ``holding`` and raises a WARN
  naming the status, its status_message, t and the held value, on every held state. A hold
  longer than ``max_hold_time_s`` of sim time (600 s; 0 = never) raises the level to ERROR while
  it keeps holding. The next STATUS_OK state runs the law again and the level returns to OK.
  The divergence rule still applies to a held state (it needs no model).
- A TetherModelError raised by the law itself still stops the commands with simulate()'s
  sentence, as before: simulate() stops there too (lockstep stays equal to it), and the
  paper's cross-quadrant maneuvers end that way at x ~ 0 (zero current), where holding a
  resistance would not bring the current back.

Actuator-following check (no extra subscription: TetherState.res_u_ohm of step k is the Res_u
the plant applied over step k-1 -> k)
- It is compared with the command this node published for step k-1 (only if it published
  one). Every step differing by more than ``actuator_mismatch_ohm`` (1 ohm) is counted
  (``actuator_mismatch_steps``); a difference lasting ``actuator_mismatch_time_s`` (300 s of
  sim time; 0 = off) or longer, counted from the time of the first command not followed, is an
  ERROR "actuator not following: commanded A ohm, applied B ohm for T s (since t = S s)" with
  ``actuator_following`` false. The node keeps commanding; once the applied value follows
  again the level returns to OK. ``x_error_m`` (x - x_ref of the newest state) and
  ``x_error_abs_max_m`` (largest |x - x_ref| since the maneuver started) go with the per-step
  diagnostics values.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from edt_interfaces.action import Maneuver
from edt_interfaces.msg import ResistanceCommand, TetherState
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.parameter import Parameter
from rclpy.task import Future

from edt_tether.contract import CONTROLLER_NODE, MANEUVER_ACTION
from edt_tether.control.scheduled import use_planned_schedule
from edt_tether.model.errors import ParameterError
from edt_tether.nodes.common import (
    LOOP_PUB_QOS,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    FieldCheck,
    ManagedNode,
    StepSequence,
    loop_codec,
    run_node,
    stamp_matches,
)
from edt_tether.nodes.params import (
    DIAGNOSTICS_SPEC,
    JOIN_SETTLE_SPEC,
    RUN_PLAN_SPEC,
    TETHER_SPECS,
    ConfigError,
    NodeParameters,
    ParamSpec,
    named_equilibrium,
    scenario_from_values,
)
from edt_tether.plan import PLAN_KEYS, read_plan
from edt_tether.protocol.goals import GoalEnd, GoalTracker, goal_rejection
from edt_tether.protocol.laws import LawSwitch
from edt_tether.protocol.monitors import ActuatorCheck, HoldMonitor, monitor_errors
from edt_tether.scenario import CONTROLLERS
from edt_tether.settings import setting

NODE_NAME = CONTROLLER_NODE
ACTION_NAME = MANEUVER_ACTION
SCENARIO_FIELDS = ("controller", "from_res_u_ohm", "quadrant", "to_res_u_ohm", "to_quadrant",
                   "maneuver_time_s", "poles_per_s", "linear_gain", "k1_per_s", "k2_per_s2", "implicit_fl",
                   "switch_radius_m", "schedule_margin", "control_period_s", "divergence_error_m",
                   "convergence_x_tolerance_m", "convergence_y_bound_m", "tether")
#: The plan keys the controller has as parameters (compared with a run plan's).
CONTROLLER_PLAN_KEYS = tuple(key for key in PLAN_KEYS if key in SCENARIO_FIELDS)
#: |x|, |y| of a state beyond this (m) is not a relative position of a tethered pair.
POSITION_LIMIT_M = 1.0e7
_STATE_FLOATS = ("x_m", "y_m", "x_dot_m_s", "y_dot_m_s", "tension_n", "current_a", "emf_v",
                 "alpha_rad", "radius_of_curvature_m", "res_total_ohm", "res_u_ohm")
_STATE_NON_NEGATIVE = ("tension_n", "alpha_rad", "radius_of_curvature_m", "res_total_ohm", "res_u_ohm")
_STATE_CHECK = FieldCheck(_STATE_FLOATS, _STATE_NON_NEGATIVE)
_STATUSES = (TetherState.STATUS_OK, TetherState.STATUS_NEAR_STRAIGHT,
             TetherState.STATUS_NEAR_ZERO_CURRENT, TetherState.STATUS_FAULT)
_STATUS_NAMES = {TetherState.STATUS_NEAR_STRAIGHT: "NEAR_STRAIGHT",
                 TetherState.STATUS_NEAR_ZERO_CURRENT: "NEAR_ZERO_CURRENT",
                 TetherState.STATUS_FAULT: "FAULT"}

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("controller", str, "control law: linear (Sec. IV), fl (Sec. V), hybrid (FL, then linear) "
              "or scheduled (a verified chain of linear laws, docs/control.md)",
              choices=CONTROLLERS),
    ParamSpec("from_res_u_ohm", float, "Res_u of the start equilibrium", "ohm", 0.0, 1.0e5,
              read_only=True),
    ParamSpec("quadrant", int, "quadrant (3 or 4) of the start equilibrium", low=3, high=4,
              read_only=True),
    ParamSpec("to_res_u_ohm", float, "Res_u of the target equilibrium", "ohm", 0.0, 1.0e5),
    ParamSpec("to_quadrant", int, "quadrant of the target: 0 = same as quadrant, 3 or 4",
              low=0, high=4),
    ParamSpec("maneuver_time_s", float, "duration of the reference x_Ad(t)", "s", 1.0e-3, 1.0e9),
    ParamSpec("poles_per_s", list, "closed-loop poles of the linear law (distinct, < 0)", "1/s",
              -10.0, 0.0, length=4),
    ParamSpec.of(setting("linear_gain")),
    ParamSpec("k1_per_s", float, "K1 of Eq. (32)", "1/s", 0.0, 1.0e3),
    ParamSpec("k2_per_s2", float, "K2 of Eq. (32)", "1/s^2", 0.0, 1.0e3),
    ParamSpec("implicit_fl", bool, "solve Eq. (33) exactly (else: previous step's alpha and R_t)"),
    ParamSpec("switch_radius_m", float, "hybrid: radius of the switching ball", "m", 0.0, 1.0e7),
    ParamSpec.of(setting("schedule_margin")),
    ParamSpec("divergence_error_m", float, "stop when A is farther than this beyond its initial "
              "distance from the target", "m", 1.0e-3, 1.0e9),
    ParamSpec("convergence_x_tolerance_m", float, "Maneuver goal succeeds within this |x - x*|",
              "m", 1.0e-6, 1.0e9),
    ParamSpec("convergence_y_bound_m", float, "Maneuver goal succeeds within this |y - y*|",
              "m", 1.0e-6, 1.0e9),
    ParamSpec("control_period_s", float, "sim time between states (t_k = k * period)", "s",
              1.0e-3, 1.0e5, read_only=True),
    ParamSpec("max_step_jump", int, "largest accepted gap between consecutive state steps",
              low=1, high=1_000_000_000),
    ParamSpec("feedback_every_steps", int, "Maneuver feedback every this many states", low=1,
              high=1_000_000),
    ParamSpec("goal_settle_time_s", float, "Maneuver goal ends this long after the reference "
              "has reached its end", "s", 0.0, 1.0e9),
    ParamSpec("hold_on_invalid_status", bool, "on a state with status NEAR_STRAIGHT, "
              "NEAR_ZERO_CURRENT or FAULT hold the last command (MODE_HOLD) instead of running the law"),
    ParamSpec("max_hold_time_s", float, "sim time a hold may last before the level rises to ERROR "
              "(0: never)", "s", 0.0, 1.0e9),
    ParamSpec("actuator_mismatch_ohm", float, "the applied Res_u differs from the command when "
              "farther than this", "ohm", 1.0e-9, 1.0e6),
    ParamSpec("actuator_mismatch_time_s", float, "sim time a mismatch must last to be an ERROR "
              "(actuator not following; 0: check off)", "s", 0.0, 1.0e9),
    RUN_PLAN_SPEC,
    JOIN_SETTLE_SPEC,
    DIAGNOSTICS_SPEC,
) + TETHER_SPECS


@dataclass
class _Goal:
    """An accepted Maneuver goal, tracked by the state callback."""

    handle: ServerGoalHandle
    done: Future
    tracker: GoalTracker


class ControllerNode(ManagedNode):
    """Wraps the control laws; see the module docstring."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self._laws = LawSwitch(named_equilibrium)
        self._goal: _Goal | None = None
        self.params = NodeParameters(self, SPECS, self._check, self._apply, ready=lambda: self.configured)

    def configure(self) -> None:
        self._laws.forget()
        self._use_run_plan()
        self.params.validate_all()
        values = self.params.values
        law = self._laws.begin()
        start, target, scenario = law.start, law.target, law.scenario
        self._control = law.control
        self._period = scenario.control_period_s  # read-only: the same for every law
        self._force_new_maneuver = False
        self._failure: str | None = None
        self._steps = StepSequence(values["max_step_jump"])
        self._law_min_ohm = math.inf
        self.diagnostics.period_s = values["diagnostics_period_s"]
        self._holds = HoldMonitor(values["max_hold_time_s"])
        self._check_actuator = ActuatorCheck(values["actuator_mismatch_ohm"],
                                             values["actuator_mismatch_time_s"])
        self._read_fault_settings(values)
        # The last command published (before any: hold the start equilibrium) and its step.
        self._last_res_u_ohm = start.res_u_ohm
        self._last_x_ref_m = start.x_m
        self._last_x_ref_dot_m_s = 0.0
        self._command_step: int | None = None
        self._x_error_abs_max_m = 0.0
        self.diagnostics.set(holding=False, actuator_following=True)

        self._command_codec = loop_codec(ResistanceCommand)
        self._command_msg = self._command_codec.blank()
        self._command_pub = self.loop_writer = self.managed_publisher(
            ResistanceCommand, RESISTANCE_COMMAND_TOPIC, LOOP_PUB_QOS)
        # the first answer waits for the loop's next node (the actuator) only: observers never delay it
        self.loop_subscription(TetherState, TETHER_STATE_TOPIC, self.only_active(self.join_gated(
            self._on_state, lambda msg: self._valid_state(msg) is None, values["join_settle_s"],
            self._command_pub, 1)))
        self._action = self.managed(ActionServer(
            self, Maneuver, ACTION_NAME, execute_callback=self._execute, goal_callback=self._on_goal,
            cancel_callback=self._on_cancel), lambda server: server.destroy())
        self._report_law()
        self.get_logger().info(
            f"{scenario.controller} law ready: target ({target.x_m:.1f}, {target.y_m:.1f}) m")

    def _use_run_plan(self) -> None:
        """The run plan's equilibria and schedule (``run_plan``; empty: solved here)."""
        path = self.params.values["run_plan"]
        if not path:
            return
        try:
            scenario = scenario_from_values(self.params.values, SCENARIO_FIELDS)
            plan = read_plan(path, scenario, CONTROLLER_PLAN_KEYS)
        except ParameterError as error:
            raise ConfigError(f"{self.get_name()}: invalid parameters: {error}") from None
        self._laws.equilibria.update(plan.equilibria())
        if plan.schedule is not None:
            use_planned_schedule(scenario, plan.schedule)
        self.get_logger().info(f"run plan {path}: {len(plan.equilibria())} equilibria"
                               + (f", a schedule of {len(plan.schedule)} stages" if plan.schedule else "")
                               + " (not solved again)")

    def _check(self, changes: dict[str, Any], values: dict[str, Any]) -> str | None:
        """Build the scenario, the target and a law from ``values``; the core's error is the reason."""
        try:
            self._laws.check(scenario_from_values(values, SCENARIO_FIELDS))
        except ParameterError as error:
            return str(error)
        return None

    def _apply(self, changes: dict[str, Any], values: dict[str, Any]) -> None:
        new_maneuver = self._laws.request(changes, self._force_new_maneuver)
        self._steps.max_jump = values["max_step_jump"]
        self.diagnostics.period_s = values["diagnostics_period_s"]
        self._read_fault_settings(values)
        if not self._check_actuator.on and self._check_actuator.since_s is not None:
            self._actuator_follows("the check was switched off")
        if new_maneuver and self._goal is not None:
            self._end_goal(self._goal.tracker.end(False, "superseded by a parameter change"))

    def _read_fault_settings(self, values: dict[str, Any]) -> None:
        """The monitors' settings (edt_tether.protocol.monitors)."""
        self._hold_on_invalid = values["hold_on_invalid_status"]
        self._holds.max_hold_s = values["max_hold_time_s"]
        self._check_actuator.mismatch_ohm = values["actuator_mismatch_ohm"]
        self._check_actuator.mismatch_time_s = values["actuator_mismatch_time_s"]

    def _install(self, time_s: float, x_m: float) -> None:
        """Put the pending law in place at ``time_s``; a new maneuver's reference starts at ``x_m``."""
        if self._laws.install(time_s, x_m):
            self._failure = None
            self._x_error_abs_max_m = 0.0
        law = self._laws.law
        self._control = law.control
        self._report_law()
        self.get_logger().info(f"{law.scenario.controller} law from t = {law.start_time_s:g} s: target "
                               f"{law.scenario.to_res_u_ohm:g} ohm ({law.target.x_m:.1f}, "
                               f"{law.target.y_m:.1f}) m")

    def _report_law(self) -> None:
        law = self._laws.law
        self.diagnostics.set(controller=law.scenario.controller, target_x_m=law.target.x_m,
                             target_y_m=law.target.y_m, maneuver_start_s=law.start_time_s)

    def _valid_state(self, msg: TetherState) -> str | None:
        reason = _STATE_CHECK(msg)
        if reason is None and max(abs(msg.x_m), abs(msg.y_m)) > POSITION_LIMIT_M:
            reason = f"position ({msg.x_m!r}, {msg.y_m!r}) m is beyond {POSITION_LIMIT_M:g} m"
        if reason is None and msg.status not in _STATUSES:
            reason = f"status {msg.status} is not a STATUS_* value"
        if reason is None and not stamp_matches(msg.header.stamp, msg.step * self._period):
            reason = f"stamp does not match step {msg.step}"
        return reason

    def _on_state(self, msg: TetherState) -> None:
        reason = self._valid_state(msg)
        if reason is not None:
            self.reject("rejected_states", reason)
            return
        verdict = self._steps.check(msg.step)
        if not verdict.accepted:
            self.reject(f"{verdict}_states", f"step {msg.step} after {self._steps.last}")
            return
        time_s = msg.step * self._period
        if self._laws.pending:
            self._install(time_s, msg.x_m)
        if self._failure is not None:
            self.diagnostics.count("states_ignored_after_failure")
            return
        if msg.step - 1 == self._command_step and self._check_actuator.on:
            if self._check_actuator.mismatched(self._last_res_u_ohm, msg.res_u_ohm):
                self._actuator_mismatch(time_s, msg)
            elif self._check_actuator.since_s is not None:
                self._actuator_follows(f"at t = {time_s:g} s")
        # phases 1 and 2 of simulate()'s step (edt_tether.loop): the same object, not a copy
        out = self._control.step(time_s, (msg.x_m, msg.x_dot_m_s, msg.y_m, msg.y_dot_m_s),
                                 msg.status != TetherState.STATUS_OK and self._hold_on_invalid)
        if out is None:
            self._hold(time_s, msg)
            return
        if isinstance(out, str):
            self._fail(out)
            return
        if self._holds.holding:
            self._end_hold(time_s)
        if out.res_u_ohm < 0.0:
            self.diagnostics.count("infeasible_commands")
        if out.res_u_ohm < self._law_min_ohm:
            self._law_min_ohm = out.res_u_ohm
            self.diagnostics.set(res_u_law_min_ohm=out.res_u_ohm)
        if not out.authority:
            self.diagnostics.count("authority_lost")
        self._command(time_s, msg, max(out.res_u_ohm, 0.0), int(out.mode), out.x_ref_m, out.x_ref_dot_m_s)

    def _command(self, time_s: float, msg: TetherState, res_u_ohm: float, mode: int, x_ref_m: float,
                 x_ref_dot_m_s: float) -> None:
        """Publish the command answering state ``msg``; remember it; the per-step diagnostics values."""
        command = self._command_msg  # one record, refilled and encoded (plant_node._publish_state)
        command.res_u_ohm, command.mode, command.step = res_u_ohm, mode, msg.step
        command.x_ref_m, command.x_ref_dot_m_s = x_ref_m, x_ref_dot_m_s
        command.header = msg.header
        self._command_pub.publish(self._command_codec.encode(command))
        self._last_res_u_ohm = res_u_ohm
        self._last_x_ref_m = x_ref_m
        self._last_x_ref_dot_m_s = x_ref_dot_m_s
        self._command_step = msg.step
        x_error_m = msg.x_m - x_ref_m
        if abs(x_error_m) > self._x_error_abs_max_m:
            self._x_error_abs_max_m = abs(x_error_m)
        switch = getattr(self._control.controller, "switch_time_s", None)
        self.diagnostics.put(last_step=msg.step, hybrid_switch_time_s=switch, x_error_m=x_error_m,
                             x_error_abs_max_m=self._x_error_abs_max_m)
        if self._goal is not None:
            self._track_goal(time_s, msg, x_ref_m)

    def _hold(self, time_s: float, msg: TetherState) -> None:
        """State outside the model's validity: the last command again, as MODE_HOLD, and a WARN."""
        update = self._holds.hold(time_s, self._last_res_u_ohm, _STATUS_NAMES[msg.status],
                                  msg.status_message)
        if update.started:
            self.diagnostics.set(holding=True)
            self.get_logger().warning(update.text)
        self.diagnostics.count("held_states")
        if update.error_started:
            self.get_logger().error(f"hold longer than max_hold_time_s = {self._holds.max_hold_s:g} s: "
                                    f"{update.text}")
        if update.level_changed:
            self._update_level()
        self.diagnostics.warn(update.text)  # after the level: WARN unless an ERROR stands
        self._command(time_s, msg, self._last_res_u_ohm, ResistanceCommand.MODE_HOLD, self._last_x_ref_m,
                      self._last_x_ref_dot_m_s)

    def _end_hold(self, time_s: float) -> None:
        self.get_logger().info(self._holds.end(time_s))
        self.diagnostics.set(holding=False)
        self._update_level()

    def _actuator_mismatch(self, time_s: float, msg: TetherState) -> None:
        """The applied Res_u of state ``msg`` is not the command of the previous step."""
        self.diagnostics.count("actuator_mismatch_steps")
        previous_s = (msg.step - 1) * self._period
        update = self._check_actuator.mismatch(time_s, previous_s, self._last_res_u_ohm, msg.res_u_ohm)
        if update.error_started:
            self.get_logger().error(update.error)
            self.diagnostics.set(actuator_following=False)
        if update.error is not None:
            self._update_level()
        elif update.error_cleared:
            self.diagnostics.set(actuator_following=True)
            self._update_level()

    def _actuator_follows(self, when: str) -> None:
        if self._check_actuator.follows():
            self.get_logger().info(f"actuator following again ({when})")
            self.diagnostics.set(actuator_following=True)
            self._update_level()

    def _update_level(self) -> None:
        """/diagnostics level of the holds and the actuator check; a failure's ERROR stays.

        Called when one of them starts, changes or ends: ERROR while a hold is too long or the
        actuator does not follow (both messages if both), else OK (a hold in progress raises its
        WARN again at its next state)."""
        if self._failure is None:
            self.diagnostics.show_errors(monitor_errors(self._check_actuator, self._holds))

    def _fail(self, message: str) -> None:
        self._failure = message
        self.get_logger().error(message)
        self.diagnostics.status(DiagnosticStatus.ERROR, message)
        if self._goal is not None:
            self._end_goal(self._goal.tracker.end(False, message))

    def _on_goal(self, goal: Maneuver.Goal) -> GoalResponse:
        reason = ("the controller is not active (lifecycle)" if not self.active else
                  goal_rejection(goal.controller, goal.quadrant, goal.target_res_u_ohm, goal.maneuver_time_s))
        if reason is not None:
            self.get_logger().warning(f"Maneuver goal rejected: {reason}")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_cancel(self, _goal_handle: ServerGoalHandle) -> CancelResponse:
        return CancelResponse.ACCEPT

    async def _execute(self, goal_handle: ServerGoalHandle) -> Maneuver.Result:
        goal = goal_handle.request
        if self._goal is not None:
            self._end_goal(self._goal.tracker.end(False, "preempted by a new goal"))
        changes = [Parameter("to_res_u_ohm", value=float(goal.target_res_u_ohm)),
                   Parameter("maneuver_time_s", value=float(goal.maneuver_time_s))]
        if goal.quadrant:
            changes.append(Parameter("to_quadrant", value=int(goal.quadrant)))
        if goal.controller:
            changes.append(Parameter("controller", value=goal.controller))
        self._force_new_maneuver = True
        result = self.set_parameters_atomically(changes)
        self._force_new_maneuver = False
        if not result.successful:
            goal_handle.abort()
            return Maneuver.Result(success=False, message=result.reason)
        self._goal = _Goal(goal_handle, Future(), GoalTracker())
        return await self._goal.done

    def _track_goal(self, time_s: float, msg: TetherState, x_ref_m: float) -> None:
        goal = self._goal
        if goal.handle.is_cancel_requested:
            self._end_goal(goal.tracker.end(None, "canceled; the law keeps the new target"))
            return
        law, values = self._laws.law, self.params.values
        end = goal.tracker.track(time_s, msg.x_m, msg.y_m, law, values["goal_settle_time_s"])
        if goal.tracker.states % values["feedback_every_steps"] == 0:
            progress, x_error_m, y_error_m, sim_time_s = goal.tracker.feedback(time_s, msg.x_m, msg.y_m,
                                                                                x_ref_m, law)
            goal.handle.publish_feedback(Maneuver.Feedback(progress=progress, x_error_m=x_error_m,
                                                           y_error_m=y_error_m, sim_time_s=sim_time_s))
        if end is not None:
            self._end_goal(end)

    def _end_goal(self, end: GoalEnd) -> None:
        """Finish the active goal: succeeded, aborted or canceled (``end.success`` True, False, None)."""
        goal, self._goal = self._goal, None
        result = Maneuver.Result(success=bool(end.success), final_error_m=end.final_error_m,
                                 y_peak_to_peak_m=end.y_peak_to_peak_m, message=end.message)
        if end.success is None:
            goal.handle.canceled()
        elif end.success:
            goal.handle.succeed()
        else:
            goal.handle.abort()
        self.get_logger().info(f"Maneuver goal ended: {end.message}")
        goal.done.set_result(result)

    def deactivate(self) -> None:
        if self._goal is not None:
            self._end_goal(self._goal.tracker.end(False, "the controller was deactivated"))

    def tick(self) -> None:
        super().tick()
        if self._goal is not None and self._goal.handle.is_cancel_requested:
            self._end_goal(self._goal.tracker.end(None, "canceled; the law keeps the new target"))


def main(argv: list[str] | None = None) -> int:
    return run_node(ControllerNode, NODE_NAME, argv)


if __name__ == "__main__":
    sys.exit(main())
