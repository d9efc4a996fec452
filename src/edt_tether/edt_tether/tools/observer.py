"""The launcher's observer: the loop's messages by step and the nodes' diagnostics, and the
:class:`~edt_tether.simulation.SimulationResult` rebuilt from them; the recorder it carries.

When the observer has every sample (:func:`unreceived`)
-------------------------------------------------------
A sample can reach the observer seconds after it was written. When the launcher's process gets
no CPU for a while (two launches in one process, other tests or jobs on both cores), Fast DDS's
shared-memory port of its participant fills up (512 messages, ~170 steps of the three loop
topics) and the rest is dropped there. The reliable protocol resends it once the writer's next
heartbeat tells the reader what it missed (Fast DDS default: every 3 s;
:data:`~edt_tether.tools.processes.DISCOVERY_PROFILE` makes it 0.1 s), and until then the
reader holds every later sample of that writer back (in-order delivery). Measured with the
launcher's process stopped for 1 s mid-run: each topic stopped at ~170 steps after the stop,
and the rest arrived 0.5-1.8 s later, after the launcher had already taken 0.1 s of silence
for the end of the run (missing_steps 4-60 of 301, in 3 of 6 runs).

So the end of a run is not a quiet period but a count: each loop writer's node reports on
/diagnostics the step of the newest sample it wrote (:data:`WRITER_REPORTS`); once that
sample has arrived, so has every earlier one that is still in the writer's history (reliable,
in order). Only a topic the observer reads from an injector (whose diagnostics carry no step)
still ends on silence.
"""

from __future__ import annotations

import math
import os
import time
from collections import Counter
from collections.abc import Collection, Mapping
from typing import Any

from edt_tether.contract import (
    ACTUATOR_STATE_TOPIC,
    DIAGNOSTICS_TOPIC,
    LAUNCHER_NODE,
    NODE_NAMES,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    VIEWER_TOPICS,
    clock_topic,
    normalize_namespace,
    resolve,
    status_name,
)
from edt_tether.control.base import ControlMode, ControlOutput
from edt_tether.scenario import ScenarioSetup
from edt_tether.simulation import SimulationResult
from edt_tether.tools.faults import OBSERVED_AT_PUBLISHER, LaunchPlan

#: Each loop topic: the node whose /diagnostics report the step of the newest sample it wrote
#: there, and the key (the plant's ``step``, the controller's ``last_step``, the actuator's
#: ``step``: each set where the node publishes).
WRITER_REPORTS = {TETHER_STATE_TOPIC: ("plant_node", "step"),
                  RESISTANCE_COMMAND_TOPIC: ("controller_node", "last_step"),
                  ACTUATOR_STATE_TOPIC: ("actuator_node", "step")}
#: Message type of each loop topic (for the sentences).
LOOP_TYPES = {TETHER_STATE_TOPIC: "TetherState", RESISTANCE_COMMAND_TOPIC: "ResistanceCommand",
              ACTUATOR_STATE_TOPIC: "ActuatorState"}


def unreceived(newest: Mapping[str, int], reported: Mapping[str, int], counted: Collection[str] | None = None
               ) -> list[str]:
    """What the observer still waits for: one sentence per loop topic of ``counted`` (default
    all three) whose writer reported writing a newer step than the newest sample received.

    ``newest``: loop topic -> step of the newest sample received (-1: none); ``reported``: loop
    topic -> the step its writer's node last reported on /diagnostics (-1: no report yet).
    Reliable readers deliver each writer's samples in order: once the reported sample is in,
    every earlier one still in the writer's history is too.
    """
    waiting = []
    for topic in WRITER_REPORTS if counted is None else counted:
        have, wrote = newest.get(topic, -1), reported.get(topic, -1)
        if have < wrote:
            node, key = WRITER_REPORTS[topic]
            received = "none received" if have < 0 else f"newest received: step {have}"
            waiting.append(f"{LOOP_TYPES[topic]} up to step {wrote} ({node} {key}; {received})")
    return waiting


def counted_topics(plan: LaunchPlan) -> tuple[str, ...]:
    """The loop topics whose end :func:`unreceived` can tell in a run of ``plan``: all but those
    the observer reads from an injector (the plant's state it reads at the plant)."""
    injected = {fault.topic for fault in plan.injections} - {OBSERVED_AT_PUBLISHER}
    return tuple(topic for topic in WRITER_REPORTS if topic not in injected)


class _Observer:
    """The launcher's node: collects the loop's messages by step, and the nodes' diagnostics."""

    def __init__(self, context: Any, state_topic: str | None = None, namespace: str = "/") -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
        from rclpy.node import Node

        from edt_tether.nodes.common import DIAGNOSTICS_QOS, OBSERVER_QOS, loop_codec
        from edt_tether.protocol.cdr import decoding

        # In the run's namespace: the loop topics resolve there, /diagnostics stays global and
        # only this run's nodes' statuses (``tether_b/plant_node``) are taken. No parameter
        # services or /rosout: fewer entities for the executor to watch.
        self.node = Node(LAUNCHER_NODE, namespace=normalize_namespace(namespace), context=context,
                         start_parameter_services=False, enable_rosout=False)
        self._roles = {status_name(name, namespace): name for name in NODE_NAMES}
        self.states: dict[int, tuple[float, float, float, float]] = {}
        #: Res_u the plant integrated over the step before (TetherState.res_u_ohm), by step.
        self.state_res_u: dict[int, float] = {}
        self.commands: dict[int, tuple[float, int, float, float]] = {}
        self.applied: dict[int, float] = {}
        self.diagnostics: dict[str, dict[str, str]] = {}
        self.errors: dict[str, str] = {}
        self.first_state_wall: float | None = None
        #: Monotonic wall time of the first ResistanceCommand: the first control step.
        self.first_command_wall: float | None = None
        self.newest_step = -1
        self.last_applied_wall = 0.0
        self.last_receipt_wall = 0.0
        #: Messages received per loop topic (relative name), duplicates included.
        self.received: Counter[str] = Counter()
        #: Loop-topic samples that did not decode (not counted as received; the nodes refuse them too).
        self.undecodable = 0
        self._error_level = DiagnosticStatus.ERROR

        def subscribe(msg_type: type, topic: str, callback: Any) -> Any:
            # raw, as the nodes (protocol.cdr): the observer takes every sample of three topics,
            # and rosidl's conversion of each made it lag hundreds of steps behind a fast loop
            return self.node.create_subscription(
                msg_type, topic, decoding(loop_codec(msg_type), callback, self._undecodable), OBSERVER_QOS,
                raw=True)

        self.subscriptions = [
            subscribe(TetherState, state_topic or TETHER_STATE_TOPIC, self._on_state),
            subscribe(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, self._on_command),
            subscribe(ActuatorState, ACTUATOR_STATE_TOPIC, self._on_actuator),
        ]
        #: Loop topic (relative name) -> the absolute name the observer reads it on.
        self.topic_names = dict(zip(WRITER_REPORTS, (sub.topic_name for sub in self.subscriptions),
                                    strict=True))
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics,
                                      DIAGNOSTICS_QOS)

    def _undecodable(self, _error: Exception) -> None:
        self.undecodable += 1

    def _on_state(self, msg: Any) -> None:
        self.last_receipt_wall = time.perf_counter()
        if self.first_state_wall is None:
            self.first_state_wall = self.last_receipt_wall
        self.states[msg.step] = (msg.x_m, msg.x_dot_m_s, msg.y_m, msg.y_dot_m_s)
        self.state_res_u[msg.step] = msg.res_u_ohm
        self.newest_step = max(self.newest_step, msg.step)
        self.received[TETHER_STATE_TOPIC] += 1

    def _on_command(self, msg: Any) -> None:
        self.last_receipt_wall = time.perf_counter()
        if self.first_command_wall is None:
            self.first_command_wall = time.monotonic()
        self.commands[msg.step] = (msg.res_u_ohm, msg.mode, msg.x_ref_m, msg.x_ref_dot_m_s)
        self.received[RESISTANCE_COMMAND_TOPIC] += 1

    def _on_actuator(self, msg: Any) -> None:
        self.last_receipt_wall = self.last_applied_wall = time.perf_counter()
        self.applied[msg.step] = msg.res_u_applied_ohm
        self.received[ACTUATOR_STATE_TOPIC] += 1

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            role = self._roles.get(status.name)
            if role is None:
                continue
            self.diagnostics[role] = {kv.key: kv.value for kv in status.values}
            if status.level == self._error_level and role not in self.errors:
                self.errors[role] = status.message

    def unmatched_topics(self) -> list[str]:
        return [sub.topic_name for sub in self.subscriptions if sub.get_publisher_count() == 0]

    def counter(self, node_name: str, key: str, default: int = 0) -> int:
        try:
            return int(self.diagnostics[node_name][key])
        except (KeyError, ValueError):
            return default

    def value(self, node_name: str, key: str) -> float | None:
        try:
            return float(self.diagnostics[node_name][key])
        except (KeyError, ValueError):
            return None

    def reported_step(self, node_name: str, key: str) -> int:
        return self.counter(node_name, key, -1)

    def plant_finished(self) -> bool:
        return self.diagnostics.get("plant_node", {}).get("phase") == "finished"

    def unreceived(self, counted: Collection[str] | None = None, recorder: Any = None) -> list[str]:
        """:func:`unreceived` of the samples so far and the nodes' reports; with a ``recorder``
        (:class:`~edt_tether.tools.record.Recorder`) also each loop topic it has fewer messages
        of than this observer (its readers take the same writers' samples)."""
        newest = {TETHER_STATE_TOPIC: max(self.states, default=-1),
                  RESISTANCE_COMMAND_TOPIC: max(self.commands, default=-1),
                  ACTUATOR_STATE_TOPIC: max(self.applied, default=-1)}
        reported = {topic: self.reported_step(node, key) for topic, (node, key) in WRITER_REPORTS.items()}
        waiting = unreceived(newest, reported, counted)
        if recorder is not None:
            for topic, name in self.topic_names.items():
                if name in recorder.counts or name in recorder.topics:
                    behind = self.received[topic] - recorder.counts[name]
                    if behind > 0:
                        waiting.append(f"{behind} {LOOP_TYPES[topic]} message(s) in the recording")
        return waiting


def _fill_result(observer: _Observer, setup: ScenarioSetup, failure: str | None,
                 contiguous: bool, fill_gaps: bool = False) -> tuple[SimulationResult, int, int | None]:
    """The :class:`SimulationResult` of the received samples, the number of missing steps and
    the first of them.

    A step is recorded when its state, command and actuator state all arrived. With
    ``contiguous`` (lockstep) the record stops at the first incomplete step, as simulate()
    stops at its failure; otherwise (realtime, where a node that falls behind skips steps)
    every complete step is recorded. The step whose state made a node fail has no command and
    does not count as missing. With ``fill_gaps`` (a run with faults) a step whose state
    arrived but whose command or actuator state did not is recorded too, with a NaN command
    and reference (a gap in the plot); it still counts as missing. In such a run the applied
    value of every step is the one the plant reports it integrated (the next state's
    ``res_u_ohm``): after a lost step an actuator state can arrive for a step the plant has
    already left, and it did not act on that step.
    """
    scenario = setup.scenario
    result = SimulationResult(setup)
    period = scenario.control_period_s
    # the newest step of any topic: states held back behind a lost one are missing too
    newest = max(max(samples, default=-1)
                 for samples in (observer.states, observer.commands, observer.applied))
    first_missing = None
    gaps = 0
    held_ohm = setup.start.res_u_ohm
    gap_command = ControlOutput(math.nan, ControlMode.HOLD, math.nan, math.nan)
    for step in range(newest + 1):
        if fill_gaps:
            held_ohm = observer.state_res_u.get(step + 1, observer.applied.get(step, held_ohm))
        if not (step in observer.states and step in observer.commands and step in observer.applied):
            first_missing = step if first_missing is None else first_missing
            if fill_gaps and step in observer.states:
                result.record(step * period, observer.states[step], gap_command, held_ohm)
                gaps += 1
                continue
            if contiguous:
                break
            continue
        res_u, mode, x_ref, x_ref_dot = observer.commands[step]
        applied_ohm = held_ohm if fill_gaps else observer.applied[step]
        result.record(step * period, observer.states[step],
                      ControlOutput(res_u, ControlMode(mode), x_ref, x_ref_dot), applied_ohm)
    missing = newest + 1 - len(result.time_s) + gaps - (failure is not None)
    result.failure = failure
    controller_infeasible = observer.counter("controller_node", "infeasible_commands")
    actuator_infeasible = observer.counter("actuator_node", "infeasible_commands")
    # The controller sends max(law, 0) (the actuator refuses negative commands); with a range
    # starting at 0 the actuator never sees one below its minimum, so the controller counts.
    min_ohm = 0.0 if scenario.actuator == "ideal" else scenario.potentiometer.min_ohm
    result.infeasible_command_count = actuator_infeasible + (controller_infeasible if min_ohm == 0.0 else 0)
    result.reported_authority_lost = observer.counter("controller_node", "authority_lost")
    switch = [t for t, mode in zip(result.time_s, result.modes, strict=True)
              if mode == ControlMode.HYBRID_LINEAR]
    # the controller's own report (the hybrid's switch, the scheduled law's last stage), else
    # the first HYBRID_LINEAR command
    reported_switch = observer.value("controller_node", "hybrid_switch_time_s")
    result.hybrid_switch_time_s = reported_switch if reported_switch is not None else (
        switch[0] if switch else None)
    if observer.first_state_wall is not None:
        result.wall_time_s = max(0.0, observer.last_applied_wall - observer.first_state_wall)
    return result, max(0, missing), first_missing


def steps_per_wall_s(steps: int, wall_time_s: float) -> float | None:
    """The summary's ``steps_per_s``: ``steps`` per wall second of the observed run, or None
    (JSON null, as the summary's other undefined values) when it has no wall interval: no
    ActuatorState was received. It was ``math.inf`` once, and ``--summary`` wrote
    ``Infinity``, which is not JSON (RFC 8259) and which ``jq`` refuses."""
    return steps / wall_time_s if wall_time_s > 0.0 else None


def _empty_summary(result: SimulationResult) -> dict[str, Any]:
    """The summary of a run that failed before its first complete step (summary() needs one)."""
    return {"ok": False, "converged": False, "failure": result.failure, "final_error_m": None,
            "y_peak_to_peak_after_maneuver_m": None, "res_total_min_ohm": None,
            "res_total_max_ohm": None, "res_u_commanded_min_ohm": None,
            "infeasible_command_count": int(result.infeasible_command_count or 0),
            "wall_time_s": result.wall_time_s, "controller": result.setup.scenario.controller,
            "steps": 0}


def _status_line(observer: _Observer, setup: ScenarioSetup) -> str:
    """``t = ... s  x ...  |Z - Z*| ... m  Res ... ohm`` from the newest samples (fixed width)."""
    if not observer.states or observer.first_state_wall is None:
        return "waiting for the first state"
    step = max(observer.states)
    x_m, _, y_m, _ = observer.states[step]
    sim_s = step * setup.scenario.control_period_s
    wall_s = time.perf_counter() - observer.first_state_wall
    factor = sim_s / wall_s if wall_s > 0.0 else math.inf
    error_m = math.hypot(x_m - setup.target.x_m, y_m - setup.target.y_m)
    applied = observer.applied.get(max(observer.applied)) if observer.applied else math.nan
    res_total = applied + setup.model.inherent_resistance_ohm
    return (f"t = {sim_s:9.0f} s  x{factor:8.0f} real time  distance to target {error_m:9.2f} m  "
            f"Res {res_total:8.2f} ohm ")


def recorded_topics(plan: LaunchPlan, namespace: str = "/") -> tuple[str, ...]:
    """The absolute names ``edt launch --record`` records: the loop topics, the viewer topics,
    /clock, /diagnostics and the raw side of every injected topic."""
    raw = tuple(fault.raw_topic for fault in plan.injections)
    relative = (TETHER_STATE_TOPIC, RESISTANCE_COMMAND_TOPIC, ACTUATOR_STATE_TOPIC, *VIEWER_TOPICS, *raw)
    return tuple(resolve(name, namespace) for name in relative) + (clock_topic(namespace), DIAGNOSTICS_TOPIC)


def _start_recorder(node: Any, path: str | os.PathLike, plan: LaunchPlan, namespace: str = "/") -> Any:
    """A started :class:`~edt_tether.tools.record.Recorder` of the run's topics on ``node``."""
    from edt_tether.tools.record import Recorder

    recorder = Recorder(node, path, recorded_topics(plan, namespace))
    recorder.start()
    return recorder
