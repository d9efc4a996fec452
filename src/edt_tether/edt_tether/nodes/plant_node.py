"""plant_node: the tether model integrated in sim time; publishes /edt/tether_state and /clock.

The plant integrates with the resistance the actuator reports on /edt/actuator_state (the
applied Res_u, not the command) plus the tether's own Res_i, held over each control period
(zero-order hold, :class:`~edt_tether.model.plant.TetherPlant`).

Lockstep (``mode: lockstep``), the sequence of :func:`edt_tether.simulation.simulate`:

1. publish /clock = t_k and TetherState step k (stamp t_k = k * control_period_s);
2. the controller answers with ResistanceCommand step k, the actuator with ActuatorState
   step k (its ``update(command, period)``);
3. on ActuatorState step k, advance one period with its ``res_u_applied_ohm`` + Res_i
   (simulate()'s phase 4, :class:`edt_tether.loop.PlantPhase`) and go to 1 with k + 1.
   After step N = round(duration_s / control_period_s) and its actuator state, the plant
   stops stepping (it keeps serving parameters).

Realtime (``mode: realtime``): once the actuator state of step 0 has come back (the loop is
closed), the plant publishes state k at wall time start + t_k / real_time_factor and
integrates each period with the newest applied value it has (counted as late when that is
not the one for the current step).

Lifecycle (:class:`~edt_tether.nodes.common.ManagedNode`): configure builds the plant at
the start state; while inactive nothing but /diagnostics is published. Once active, either
mode starts ``start_delay_s`` (wall time) after the loop's own endpoints are matched: a
subscriber of the state (the controller), a publisher of the actuator state, and a publisher
and a subscriber of the command. Observers are never counted: a lifecycle manager (``edt
launch``) that wants its observers to see step 0 activates the plant only after every loop
writer has matched them. The plant sees the command topic only in the ROS graph, not the
match of the controller's writer with the actuator's reader. That link is the controller's
to wait for: the controller and the actuator hold their first answer until their own writer
has matched the next node (:class:`~edt_tether.nodes.common.JoinGate`), so the first round
trip completes only over matched writers, and realtime mode starts its clock after it.
Deactivate pauses the stepping (phase ``paused``: the state holds, an actuator state already
in flight is kept); activate resumes it (realtime re-anchors its clock).

A model failure (straight tether, zero current, ...) stops the stepping and is reported on
/diagnostics with the words simulate() uses.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from edt_interfaces.msg import ActuatorState, TetherState
from geometry_msgs.msg import PointStamped
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import Marker

from edt_tether.contract import PLANT_NODE, SUBSATELLITE_POSITION_TOPIC, TETHER_MARKER_TOPIC
from edt_tether.loop import PlantPhase
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError, TetherModelError
from edt_tether.model.plant import TetherPlant
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    CLOCK_QOS,
    CLOCK_TOPIC,
    LOOP_PUB_QOS,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    FieldCheck,
    ManagedNode,
    loop_codec,
    run_node,
    set_stamp,
    stamp_matches,
)
from edt_tether.nodes.params import (
    DIAGNOSTICS_SPEC,
    RUN_PLAN_SPEC,
    TETHER_SPECS,
    ConfigError,
    NodeParameters,
    ParamSpec,
    named_equilibrium,
    scenario_from_values,
)
from edt_tether.nodes.standard_messages import VIEWER_QOS, subsatellite_position, tether_marker
from edt_tether.plan import read_plan
from edt_tether.scenario import initial_state
from edt_tether.viz import VIEWER_DEFAULT_RATE_HZ, ViewerThrottle

NODE_NAME = PLANT_NODE
#: Scenario fields that are plant parameters.
SCENARIO_FIELDS = ("from_res_u_ohm", "quadrant", "initial_offset_m", "control_period_s", "substep_s",
                   "duration_s", "tether")
MODES = ("lockstep", "realtime")
#: The plan keys the plant has as parameters (compared with a run plan's).
PLANT_PLAN_KEYS = ("from_res_u_ohm", "quadrant", "tether")
#: An ActuatorState's commanded value is only reported (finite, >= 0); its applied value is
#: integrated, so it is bounded too (``max_applied_res_u_ohm``).
_COMMANDED_CHECK = FieldCheck(("res_u_commanded_ohm",), ("res_u_commanded_ohm",))
_APPLIED_CHECK = FieldCheck(("res_u_applied_ohm",), ("res_u_applied_ohm",))

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("mode", str, "lockstep: advance one period per actuator state of the current step; "
              "realtime: free-running at real_time_factor", choices=MODES, read_only=True),
    ParamSpec("real_time_factor", float, "realtime mode: sim seconds per wall-clock second",
              low=1.0e-3, high=1.0e6),
    ParamSpec("duration_s", float, "sim time of the run: the plant publishes the state at this "
              "time and stops stepping", "s", 1.0e-3, 1.0e9, read_only=True),
    ParamSpec("control_period_s", float, "sim time between published states (the zero-order hold)",
              "s", 1.0e-3, 1.0e5, read_only=True),
    ParamSpec("substep_s", float, "RK4 substep inside a control period", "s", 1.0e-3, 1.0e5,
              read_only=True),
    ParamSpec("from_res_u_ohm", float, "Res_u of the initial equilibrium", "ohm", 0.0, 1.0e5,
              read_only=True),
    ParamSpec("quadrant", int, "quadrant (3 or 4) of the initial equilibrium", low=3, high=4,
              read_only=True),
    ParamSpec("initial_offset_m", list, "offset (dx, dy) of A from the initial equilibrium", "m",
              -1.0e6, 1.0e6, length=2, read_only=True),
    ParamSpec("start_delay_s", float, "wall time between the plant seeing every loop endpoint and "
              "its first step: the links between the other nodes finish matching meanwhile", "s",
              0.0, 60.0),
    ParamSpec("clock_max_rate_hz", float, "most /clock messages per wall-clock second (0: one per "
              "state); the first and last states always publish it", "Hz", 0.0, 1.0e6),
    ParamSpec("viewer_max_rate_hz", float, "most edt/subsatellite_position and edt/tether_marker "
              "messages per wall second (0: one per state; -1: the mode's default, every state in "
              "lockstep, 10 Hz in realtime); the first and last states always go out", "Hz",
              -1.0, 1.0e6),
    ParamSpec("near_straight_tension_ratio", float, "status NEAR_STRAIGHT above this fraction of "
              "the tether's yield load", low=0.0, high=1.0),
    ParamSpec("near_zero_current_a", float, "status NEAR_ZERO_CURRENT below this |I|", "A", 0.0, 1.0e3),
    ParamSpec("lockstep_timeout_s", float, "lockstep: wall time to wait for the actuator state of "
              "the current step before advancing with the last applied value (counted as "
              "lockstep_timeouts); 0 waits for ever", "s", 0.0, 3600.0),
    ParamSpec("max_applied_res_u_ohm", float, "an ActuatorState applying more is refused as out of "
              "range (default: the laws' open-circuit command)", "ohm", 1.0, 1.0e12),
    RUN_PLAN_SPEC,
    DIAGNOSTICS_SPEC,
) + TETHER_SPECS


class PlantNode(ManagedNode):
    """Wraps :class:`TetherPlant`; see the module docstring for the protocol."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self._phase = "unconfigured"
        self.params = NodeParameters(self, SPECS, self._check, self._apply, ready=lambda: self.configured)

    def configure(self) -> None:
        self.params.validate_all()
        values = self.params.values
        try:
            scenario = scenario_from_values(values, SCENARIO_FIELDS)
            model = TetherModel(scenario.tether)
            if values["run_plan"]:  # the launcher's solve, not again here
                start = read_plan(values["run_plan"], scenario, PLANT_PLAN_KEYS).start
            else:
                start = named_equilibrium("from_res_u_ohm", scenario.from_res_u_ohm, scenario.quadrant,
                                          scenario.tether)
        except ParameterError as error:
            raise ConfigError(f"{self.get_name()}: invalid parameters: {error}") from None
        self._plant = TetherPlant(model, initial_state(scenario, start), scenario.substep_s)
        # phase 4 of simulate()'s step (edt_tether.loop): the same object, not a copy
        self._integration = PlantPhase(self._plant, model.inherent_resistance_ohm, scenario.control_period_s)
        # A second model for the published quantities, so that the integrating model's arc
        # warm start sees exactly the calls simulate() makes.
        self._probe = TetherModel(scenario.tether)
        self._max_tension_n = scenario.tether.max_tension_n
        self._read_status_limits(values)
        self._state_codec = loop_codec(TetherState)
        self._state_msg = self._state_codec.blank()
        self._state_msg.header.frame_id = "orbital"
        self._res_i = self._integration.res_i_ohm
        self._period = scenario.control_period_s
        self._final_step = int(round(scenario.duration_s / scenario.control_period_s))
        self._lockstep = values["mode"] == "lockstep"
        self._step = 0
        self._applied_ohm = start.res_u_ohm
        self._applied_step = -1
        self._phase = "inactive"
        #: The phase a deactivate paused (resumed by the next activate).
        self._paused_phase: str | None = None
        self._started_wall = self._last_step_wall = 0.0
        #: Wall time the actuator state of step 0 came back: the loop had gone round once.
        self._loop_closed_wall: float | None = None
        self._anchor = (0.0, 0)
        self._last_clock_wall = -math.inf
        #: Newest /clock stamp the rate limit held back; tick() sends it once the limit allows.
        self._pending_clock: Any = None
        self._matched_wall = 0.0
        self.diagnostics.period_s = values["diagnostics_period_s"]

        self._state_pub = self.loop_writer = self.managed_publisher(TetherState, TETHER_STATE_TOPIC,
                                                                    LOOP_PUB_QOS)
        self._clock_pub = self.managed_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self._clock_codec = loop_codec(Clock)  # sent as bytes too: no Clock and Time built per message
        self._clock_msg = self._clock_codec.blank()
        # the standard-message views of the state (RViz, Foxglove): never part of the loop
        self._position_pub = self.managed_publisher(PointStamped, SUBSATELLITE_POSITION_TOPIC, VIEWER_QOS)
        self._marker_pub = self.managed_publisher(Marker, TETHER_MARKER_TOPIC, VIEWER_QOS)
        self._viewer = ViewerThrottle(self._viewer_rate_hz(values))
        self._viewer_watched = False
        self._last_viewer_check = -math.inf
        self._actuator_sub = self.loop_subscription(
            ActuatorState, ACTUATOR_STATE_TOPIC, self.guard(self._on_actuator_state))
        self.diagnostics.set(phase=self._phase, step=0, final_step=self._final_step, mode=values["mode"])
        self.get_logger().info(
            f"{values['mode']} plant configured: start ({start.x_m:.1f}, {start.y_m:.1f}) m, "
            f"{self._final_step} periods of {self._period:g} s")

    def activate(self) -> None:
        if self._phase == "inactive":
            self._phase = "waiting"
            self.get_logger().info("active: waiting for the loop's nodes to match")
        elif self._phase == "paused":
            self._phase, self._paused_phase = self._paused_phase, None
            now = time.monotonic()
            self._anchor = (now, self._step)  # realtime: the clock goes on from here
            self._last_step_wall = now
            self.get_logger().info(f"resumed at step {self._step} ({self._phase})")
            if self._lockstep and self._phase == "running" and self._applied_step == self._step:
                self._answered()  # the answer to the current step came while paused

    def deactivate(self) -> None:
        if self._phase in ("waiting", "matched"):
            self._phase = "inactive"
        elif self._phase in ("running", "priming"):
            self._paused_phase, self._phase = self._phase, "paused"
            self.get_logger().info(f"paused at step {self._step}: the state holds until activated")

    def release(self) -> None:
        super().release()
        self._phase = "unconfigured"

    @staticmethod
    def _check(changes: dict[str, Any], values: dict[str, Any]) -> str | None:
        try:
            scenario_from_values(values, SCENARIO_FIELDS)
        except ParameterError as error:
            return str(error)
        return None

    @staticmethod
    def _viewer_rate_hz(values: dict[str, Any]) -> float:
        rate = values["viewer_max_rate_hz"]
        return VIEWER_DEFAULT_RATE_HZ[values["mode"]] if rate < 0.0 else rate

    def _read_status_limits(self, values: dict[str, Any]) -> None:
        """The NEAR_STRAIGHT tension (N) and NEAR_ZERO_CURRENT current (A) of the published status."""
        self._near_straight_n = values["near_straight_tension_ratio"] * self._max_tension_n
        self._near_zero_current_a = values["near_zero_current_a"]

    def _apply(self, changes: dict[str, Any], values: dict[str, Any]) -> None:
        self._read_status_limits(values)
        if "viewer_max_rate_hz" in changes:
            self._viewer = ViewerThrottle(self._viewer_rate_hz(values))
        if "real_time_factor" in changes:
            self._anchor = (time.monotonic(), self._step)
        self.diagnostics.period_s = values["diagnostics_period_s"]

    def _matched(self) -> bool:
        """The loop's own endpoints only: observers never delay or block the start."""
        return (self._state_pub.get_subscription_count() >= 1
                and self._actuator_sub.get_publisher_count() >= 1
                and self.count_publishers(RESISTANCE_COMMAND_TOPIC) >= 1
                and self.count_subscribers(RESISTANCE_COMMAND_TOPIC) >= 1)

    def _publish_state(self) -> None:
        """TetherState of the current step, sent as CDR bytes (:mod:`edt_tether.protocol.cdr`:
        rosidl's conversion skipped). One record is reused and refilled: building a TetherState
        (every field set to its default by its checked setters, a new Header and Time) cost more
        than its publish (18 us against 2 us for the fields set here;
        benchmarks/bench_dds_lockstep.py)."""
        time_s = self._step * self._period
        x, x_dot, y, y_dot = self._plant.state
        msg = self._state_msg
        msg.x_m, msg.y_m, msg.x_dot_m_s, msg.y_dot_m_s, msg.step = x, y, x_dot, y_dot, self._step
        msg.res_u_ohm = self._applied_ohm
        msg.res_total_ohm = res_total = self._applied_ohm + self._res_i
        set_stamp(msg.header.stamp, time_s)
        try:
            ev = self._probe.evaluate(x, y, x_dot, y_dot, res_total)
        except TetherModelError as error:
            msg.tension_n = msg.current_a = msg.emf_v = msg.alpha_rad = msg.radius_of_curvature_m = 0.0
            msg.status, msg.status_message = TetherState.STATUS_FAULT, f"{type(error).__name__}: {error}"
        else:
            msg.tension_n, msg.current_a, msg.emf_v = ev.tension_n, ev.current_a, ev.emf_v
            msg.alpha_rad, msg.radius_of_curvature_m = ev.alpha_rad, ev.radius_m
            if ev.tension_n > self._near_straight_n:
                msg.status, msg.status_message = TetherState.STATUS_NEAR_STRAIGHT, "tension near yield"
            elif abs(ev.current_a) < self._near_zero_current_a:
                msg.status, msg.status_message = TetherState.STATUS_NEAR_ZERO_CURRENT, "current near zero"
            elif msg.status != TetherState.STATUS_OK:
                msg.status, msg.status_message = TetherState.STATUS_OK, ""
        self._publish_clock(msg.header.stamp)
        self._state_pub.publish(self._state_codec.encode(msg))
        edge = self._step in (0, self._final_step)
        if edge:  # the first and last state look afresh: a reader may have matched since the last look
            self._watch_viewers(fresh=True)
        if self._viewer_watched and self._viewer.due(time.monotonic(), force=edge):
            self._publish_views(msg)

    def _publish_views(self, msg: TetherState) -> None:
        """The state as PointStamped and LINE_STRIP Marker (same stamp, frame ``orbital``)."""
        self._position_pub.publish(subsatellite_position(msg))
        try:
            marker = tether_marker(msg)
        except ValueError:  # no arc to draw (a straight tether, a non-finite alpha)
            self.diagnostics.count("markers_not_drawn")
            return
        self._marker_pub.publish(marker)

    def _watch_viewers(self, fresh: bool = False) -> None:
        """Whether anybody reads the viewer topics (checked every 0.1 s wall, or now if ``fresh``):
        nobody, no cost."""
        now = time.monotonic()
        if fresh or now - self._last_viewer_check >= 0.1:
            self._last_viewer_check = now
            self._viewer_watched = (self._position_pub.get_subscription_count()
                                    + self._marker_pub.get_subscription_count()) > 0

    def _publish_clock(self, stamp: Any) -> None:
        """/clock at most ``clock_max_rate_hz``: each one costs every use_sim_time node a callback,
        and the loop itself runs on the step indices, not on /clock. A held-back stamp is sent by
        :meth:`_publish_pending_clock` (newest only), so that the other nodes' sim time reaches
        the newest state when the loop pauses (the actuator watchdog runs on it)."""
        self._pending_clock = stamp
        self._publish_pending_clock(force=self._step in (0, self._final_step))

    def _publish_pending_clock(self, force: bool = False) -> None:
        """The held-back stamp, if the rate limit allows it now (or ``force``)."""
        rate_hz = self.params.values["clock_max_rate_hz"]
        now = time.monotonic()
        if force or rate_hz == 0.0 or now - self._last_clock_wall >= 1.0 / rate_hz:
            clock = self._clock_msg.clock
            clock.sec, clock.nanosec = self._pending_clock.sec, self._pending_clock.nanosec
            self._clock_pub.publish(self._clock_codec.encode(self._clock_msg))
            self._last_clock_wall = now
            self._pending_clock = None

    def _on_actuator_state(self, msg: ActuatorState) -> None:
        reason = (_COMMANDED_CHECK(msg)
                  or _APPLIED_CHECK(msg, self.params.values["max_applied_res_u_ohm"]))
        if reason is None and not stamp_matches(msg.header.stamp, msg.step * self._period):
            reason = f"stamp does not match step {msg.step}"
        if reason is not None:
            self.reject("rejected_actuator_states", reason)
            return
        if self._phase == "paused" and self._applied_step < msg.step <= self._step:
            # the answer to a step sent before the pause: kept, acted on when activated
            self._applied_ohm = msg.res_u_applied_ohm
            self._applied_step = msg.step
            return
        if self._phase == "priming" and msg.step == 0:
            self._applied_ohm = msg.res_u_applied_ohm
            self._applied_step = 0
            self._phase = "running"
            self._anchor = (self._close_loop(), 0)
            self.get_logger().info("loop closed: free-running")
            return
        if self._phase == "finished" and self._applied_step < msg.step <= self._step:
            # realtime: the answer to the last state arrives after the plant has finished
            self._applied_ohm = msg.res_u_applied_ohm
            self._applied_step = msg.step
            return
        if self._phase != "running" or msg.step <= self._applied_step:
            self.reject("stale_actuator_states", f"step {msg.step} is not newer than "
                        f"{self._applied_step} (phase {self._phase})")
            return
        if msg.step > self._step:
            self.reject("rejected_actuator_states", f"step {msg.step} is ahead of the plant's {self._step}")
            return
        self._applied_ohm = msg.res_u_applied_ohm
        self._applied_step = msg.step
        if msg.step == 0:
            self._close_loop()
        if self._lockstep:
            if msg.step < self._step:
                # the answer to a step the plant has already left after lockstep_timeout_s: the
                # resistor is there now, but the step the plant waits for is still unanswered
                self.diagnostics.count("late_actuator_states")
            else:
                self._answered()

    def _close_loop(self) -> float:
        """Note the wall time the loop closed (the actuator state of step 0 is in); returns it."""
        self._loop_closed_wall = time.monotonic()
        return self._loop_closed_wall

    def _answered(self) -> None:
        """Lockstep: the current step k is answered; phase 4 unless k is the last step."""
        if self._step == self._final_step:
            self._finish()
        else:
            self._advance()

    def _advance(self) -> None:
        self._last_step_wall = time.monotonic()
        if self._applied_step != self._step:
            self.diagnostics.count("late_steps")
        failure = self._integration.advance(self._step * self._period, self._applied_ohm)
        if failure is not None:
            self._fail(failure)
            return
        self._step += 1
        self._publish_state()
        if not self._lockstep and self._step == self._final_step:
            self._finish()

    def _start(self) -> None:
        # Realtime primes the loop: its clock starts once step 0 has gone round, so that a
        # link still matching cannot cost the first steps (a late reader keeps only its newest 10).
        self._phase = "running" if self._lockstep else "priming"
        self._started_wall = self._last_step_wall = time.monotonic()
        self._anchor = (self._started_wall, 0)
        self.get_logger().info("loop matched: stepping" if self._lockstep else
                               "loop matched: waiting for step 0 to go round the loop")
        self._publish_state()

    def _finish(self) -> None:
        self._phase = "finished"
        now = time.monotonic()
        wall = now - self._started_wall
        # Steps 1..N, after the first round trip: that one waits for the controller's and the
        # actuator's join gates (join_settle_s each) and the first deliveries on new links.
        loop_wall = math.nan if self._loop_closed_wall is None else now - self._loop_closed_wall
        rate, loop_rate = _rate(self._step, wall), _rate(self._step, loop_wall)
        x, x_dot, y, y_dot = self._plant.state
        # The loop's own rate and end state, for a run without observers (the DDS benchmark).
        self.diagnostics.set(wall_time_s=wall, steps_per_s=rate, closed_loop_wall_time_s=loop_wall,
                             closed_loop_steps_per_s=loop_rate,
                             final_x_m=x, final_y_m=y, final_x_dot_m_s=x_dot, final_y_dot_m_s=y_dot)
        self.get_logger().info(f"finished: {self._step} steps to t = {self._step * self._period:g} s "
                               f"in {wall:.3f} s wall ({rate:.0f} steps/s; "
                               f"{loop_rate:.0f} steps/s after the first round trip)")

    def _fail(self, message: str) -> None:
        self._phase = "failed"
        self.get_logger().error(message)
        self.diagnostics.status(DiagnosticStatus.ERROR, message)

    def _deadline(self) -> float:
        anchor_wall, anchor_step = self._anchor
        return anchor_wall + (self._step + 1 - anchor_step) * self._period / self.params.values[
            "real_time_factor"]

    def spin_timeout_s(self) -> float:
        if self._phase == "running" and not self._lockstep:
            return min(0.05, max(0.0, self._deadline() - time.monotonic()))
        return 0.05

    def tick(self) -> None:
        if not self.configured:
            self.diagnostics.set(phase=self._phase)
            super().tick()
            return
        self._watch_viewers()
        if self._phase == "waiting" and self._matched():
            self._phase = "matched"
            self._matched_wall = time.monotonic()
        elif self._phase == "matched" and (
                time.monotonic() - self._matched_wall >= self.params.values["start_delay_s"]):
            self._start()
        elif self._phase == "running" and self._lockstep:
            timeout_s = self.params.values["lockstep_timeout_s"]
            if timeout_s > 0.0 and time.monotonic() - self._last_step_wall >= timeout_s:
                # the actuator state of this step is lost (dropped, refused, actuator gone):
                # go on with the last applied value rather than hang; _advance counts a late step
                self.diagnostics.count("lockstep_timeouts")
                self.diagnostics.warn(f"no actuator state for step {self._step} within {timeout_s:g} s: "
                                      f"advancing with {self._applied_ohm:g} ohm of step "
                                      f"{self._applied_step}")
                self._answered()
        elif self._phase == "running" and not self._lockstep:
            now = time.monotonic()
            deadline = self._deadline()
            if now >= deadline:
                if now - deadline > self._period / self.params.values["real_time_factor"]:
                    self.diagnostics.count("overruns")
                self._advance()
        if self._pending_clock is not None:
            self._publish_pending_clock()
        self.diagnostics.set(phase=self._phase, step=self._step, applied_step=self._applied_step)
        super().tick()


def _rate(steps: int, wall_s: float) -> float:
    """Steps per wall second (inf for no wall time, NaN for an unknown one)."""
    return steps / wall_s if wall_s > 0.0 else (math.nan if math.isnan(wall_s) else math.inf)


def main(argv: list[str] | None = None) -> int:
    return run_node(PlantNode, NODE_NAME, argv)


if __name__ == "__main__":
    sys.exit(main())
