"""What the three nodes share over rclpy: QoS, stamps, /diagnostics, the managed-node base, main loop.

The ROS-free parts live in :mod:`edt_tether.protocol` (message checks, step sequencing, the
join gate, the status bookkeeping behind /diagnostics) and are re-exported here for the nodes.

Topics and QoS (chosen per topic; all three loop topics use the same profile)

=========================  ============================  ==========================================
topic                      type                          QoS
=========================  ============================  ==========================================
/edt/tether_state          edt_interfaces/TetherState    reliable, transient-local; writers keep-last
/edt/resistance_command    edt_interfaces/ResistanceCmd  1000, loop readers keep-last 10, observers
/edt/actuator_state        edt_interfaces/ActuatorState  (launcher, recorder) keep-last 100000
/clock                     rosgraph_msgs/Clock           best-effort, keep-last 1, volatile
/diagnostics               diagnostic_msgs/Diagnostic…   reliable, keep-last 10, volatile
=========================  ============================  ==========================================

- Reliable: in lockstep a lost sample would stall the loop; in realtime a lost command would
  silently hold the resistor.
- Writers keep the last 1000 samples: a reliable keep-last writer drops a sample that a slow
  reader has not acknowledged once its history is full, so an observer that lags behind the
  loop for a moment (a loaded machine; the launcher collects all three topics) would lose
  steps with a short history. 1000 steps are ~1 s of lockstep at full speed; memory stays
  bounded (~0.3 MB per topic).
- Loop readers keep the last 10: lockstep has one sample in flight per topic, so any depth
  works; in realtime a node that falls behind (a retarget solves an equilibrium for ~1 s) gets
  the newest ten and skips the rest instead of replaying stale steps.
- Observers keep 100000 so that nothing is dropped on their side either.
- Transient-local: a reader that matches after the first sample was written (discovery of the
  controller -> actuator link may complete after the plant saw both endpoints) still gets it,
  so the lockstep start cannot lose step 0. Volatile readers (``ros2 topic echo``) stay
  compatible.
- /clock as ROS itself does (rclpy's TimeSource subscribes best-effort, depth 1; rclcpp's
  ClockQoS): only the newest time matters. The loop never depends on /clock: every message
  carries its step index and sim-time stamp. The plant rate-limits it (``clock_max_rate_hz``):
  each one costs every use_sim_time node a callback.
- /diagnostics as diagnostic_updater publishes it.

Every incoming message is checked (non-finite, negative or out-of-range fields, stamp not
matching its step, stale or out-of-order step); a bad one is counted, reported on /diagnostics
and never applied. Callbacks are wrapped so that no message can raise out of the executor.
"""

from __future__ import annotations

import functools
import math
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNodeMixin, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from edt_tether.contract import (  # noqa: F401 - the nodes' and tools' names, re-exported  # noqa: E402, F401
    ACTUATOR_STATE_TOPIC,
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    EXIT_CONFIG,
    EXIT_ERROR,
    LOOP_READER_DEPTH,
    LOOP_WRITER_DEPTH,
    OBSERVER_DEPTH,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    status_name,
)
from edt_tether.nodes.params import ConfigError, wildcard_defaults_text
from edt_tether.protocol.cdr import Codec, decoding
from edt_tether.protocol.checks import (  # noqa: F401 - re-exported for the nodes
    STAMP_TOLERANCE_NS,
    FieldCheck,
    bad_fields,
    stamp_matches,
    stamp_ns,
)
from edt_tether.protocol.join import JoinGate  # noqa: F401 - re-exported for the nodes and tests
from edt_tether.protocol.sequencing import StepSequence, Verdict  # noqa: F401
from edt_tether.protocol.status import NodeStatus
from edt_tether.protocol.transitions import refusal, transition_available


def _loop_qos(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


LOOP_PUB_QOS = _loop_qos(LOOP_WRITER_DEPTH)
LOOP_SUB_QOS = _loop_qos(LOOP_READER_DEPTH)
OBSERVER_QOS = _loop_qos(OBSERVER_DEPTH)
#: For tools and tests that publish on a loop topic.
LOOP_QOS = LOOP_PUB_QOS
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)


@functools.cache
def loop_codec(msg_type: type) -> Codec:
    """The CDR codec of a loop message type (one per type and process)."""
    return Codec(msg_type)


#: How often a node's main loop asks rclpy whether its context is still up (s, wall).
OK_CHECK_PERIOD_S = 0.05

#: Environment variable choosing the executor (:func:`make_executor`): ``events`` or ``single``.
EXECUTOR_VARIABLE = "EDT_EXECUTOR"
def to_stamp(time_s: float) -> Time:
    """Sim time (s, >= 0) as a builtin_interfaces/Time, rounded to the nanosecond."""
    total_ns = round(time_s * 1e9)
    return Time(sec=total_ns // 1_000_000_000, nanosec=total_ns % 1_000_000_000)


def set_stamp(stamp: Time, time_s: float) -> None:
    """Write the sim time ``time_s`` (s, >= 0) into ``stamp`` in place, as :func:`to_stamp` rounds it."""
    stamp.sec, stamp.nanosec = divmod(round(time_s * 1e9), 1_000_000_000)


class Diagnostics(NodeStatus):
    """:class:`~edt_tether.protocol.status.NodeStatus` published on /diagnostics as a
    DiagnosticArray of one DiagnosticStatus named by the node's fully qualified name."""

    def __init__(self, node: Node, period_s: float) -> None:
        super().__init__(period_s)
        self._node = node
        self._name = status_name(node.get_name(), node.get_namespace())
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)

    def publish(self) -> None:
        level, message = self.level, self.message
        status = DiagnosticStatus(level=level, name=self._name, message=message, hardware_id="edt",
                                  values=[KeyValue(key=k, value=v) for k, v in self.snapshot()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(array)


class EdtNode(Node):
    """Base of the three nodes: guarded callbacks, diagnostics, the hook of the main loop."""

    def __init__(self, node_name: str) -> None:
        super().__init__(node_name)
        #: The executable's node name (``plant_node`` ...): the key of its package defaults,
        #: whatever ``-r __node:=`` renamed the node to at run time.
        self.executable_name = node_name
        self.diagnostics = Diagnostics(self, 1.0)
        self._gates: list[tuple[JoinGate, Callable[[Any], bool], Callable[[Any], None], Any, int]] = []
        self._activity = 0
        self._seen_activity = 0
        self._last_activity_wall = time.monotonic()

    def guard(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """``callback`` that counts and logs any exception instead of raising into the executor."""

        def guarded(msg: Any) -> None:
            self._activity += 1
            try:
                callback(msg)
            except Exception as error:  # noqa: BLE001 - a node must survive any message
                self.diagnostics.count("callback_errors")
                self.get_logger().error(f"{callback.__name__}: {type(error).__name__}: {error}",
                                        throttle_duration_sec=1.0)

        guarded.__name__ = callback.__name__
        return guarded

    def join_gated(self, callback: Callable[[Any], None], is_valid: Callable[[Any], bool],
                   settle_s: float, writer: Any = None, readers: int = 1) -> Callable[[Any], None]:
        """``callback`` guarded and behind a :class:`JoinGate` of ``settle_s``, which :meth:`tick`
        releases; ``is_valid`` tells the samples the callback would accept by their fields. With
        ``writer`` (the publisher of the node's answers), the gate also waits until it has
        matched ``readers`` subscriptions."""
        ready = None if writer is None else (lambda: writer.get_subscription_count() >= readers)
        gate = JoinGate(settle_s, ready)
        guarded = self.guard(callback)
        self._gates.append((gate, is_valid, guarded, writer, readers))

        def gated(msg: Any) -> None:
            if gate.admit(msg):
                guarded(msg)

        gated.__name__ = callback.__name__
        return gated

    #: See :attr:`JoinGate.WAIT_LOG_AFTER_S`.
    WAIT_LOG_AFTER_S = JoinGate.WAIT_LOG_AFTER_S

    def _release_gates(self) -> None:
        for gate, is_valid, guarded, writer, readers in self._gates:
            superseded = gate.release(is_valid, guarded)
            if superseded:
                self.diagnostics.count("superseded_on_join", superseded)
                self.get_logger().info(f"joined a running loop: {superseded} older samples of "
                                       f"{guarded.__name__} superseded by the newest one")
            if gate.wait_report_due():
                self.get_logger().warning(
                    f"holding step {gate.newest_held_step()} for {gate.held_for_s():.1f} s: "
                    f"{writer.topic_name} has matched {writer.get_subscription_count()} of its {readers} "
                    "readers (the loop's next node); the node answers once it has matched")
        self._gates = [entry for entry in self._gates if not entry[0].is_open]

    def reject(self, what: str, reason: str) -> None:
        """Count a refused message, say why (throttled log) and raise a WARN on /diagnostics."""
        self.diagnostics.count(what)
        self.diagnostics.warn(f"{what}: {reason}")
        self.get_logger().warning(f"{what}: {reason}", throttle_duration_sec=1.0)

    def spin_timeout_s(self) -> float:
        """Longest wait of the next ``spin_once`` (the main loop's tick resolution)."""
        return 0.05

    #: Wall time without a callback after which the node counts as idle (s). A busy lockstep
    #: loop has gaps of a few ms between its messages, in which a per-spin idle test made the
    #: actuator and controller publish /diagnostics at ~80 Hz.
    IDLE_AFTER_S = 0.1

    def tick(self) -> None:
        """Called by the main loop after every ``spin_once``."""
        if self._gates:
            self._release_gates()
        now = time.monotonic()
        if self._activity != self._seen_activity:
            self._seen_activity = self._activity
            self._last_activity_wall = now
        self.diagnostics.tick(now - self._last_activity_wall >= self.IDLE_AFTER_S)


class ManagedNode(LifecycleNodeMixin, EdtNode):
    """A managed (lifecycle) node: the standard ROS 2 state machine over :class:`EdtNode`.

    ========================  ================================================================
    transition                what the node does (subclasses fill in the hooks)
    ========================  ================================================================
    configure                 :meth:`configure`: check every parameter together (the core's
                              validation) and build the objects, publishers and subscriptions;
                              a refusal is FAILURE, an ERROR on /diagnostics naming the
                              parameter, and the node stays unconfigured
    activate                  :meth:`activate`: start (the plant steps once its loop peers have
                              matched; controller and actuator answer)
    deactivate                :meth:`deactivate`: hold safely (the plant pauses, the controller
                              sends nothing, the actuator keeps its wiper; messages received
                              meanwhile are counted ``inactive_drops``)
    cleanup / shutdown        :meth:`release`: destroy what configure built
    ========================  ================================================================

    ``autostart`` (parameter, default true): configure and activate at start-up without a
    manager, for ``ros2 run``; a configure refusal then ends the process with status 2 and one
    line on stderr. ``edt launch`` and the ROS launch file start the nodes with ``autostart:
    false`` and drive the transitions through the standard lifecycle services.

    /diagnostics goes out in every state (``lifecycle``: unconfigured / inactive / active /
    finalized), so a manager sees a refusal and the matching of the loop writers
    (``loop_readers``) before it activates.
    """

    #: Wall time between two updates of ``loop_readers`` (a graph query) on /diagnostics (s).
    READERS_PERIOD_S = 0.1

    def __init__(self, node_name: str) -> None:
        EdtNode.__init__(self, node_name)
        LifecycleNodeMixin.__init__(self)
        # rclpy's change_state service raises RCLError out of the executor (the process dies)
        # on a transition the current state does not have, e.g. a second `ros2 lifecycle set
        # plant_node configure`; such a request is answered success = false instead.
        self._change_state_unguarded = self._service_change_state.callback
        self._service_change_state.callback = self._change_state_if_available
        self.autostart = bool(self.declare_parameter(
            "autostart", True, ParameterDescriptor(
                description="configure and activate at start-up without a lifecycle manager "
                "(edt launch and the launch file set false and drive the transitions)",
                read_only=True)).value)
        self.active = False
        self.configured = False
        self.config_error: str | None = None
        #: The publisher whose matched readers go to /diagnostics as ``loop_readers``.
        self.loop_writer: Any = None
        self._entities: list[tuple[Callable[[Any], Any], Any]] = []
        self._last_readers_wall = -math.inf
        self._starting_by_itself = False
        self.diagnostics.set(lifecycle="unconfigured")

    def _change_state_if_available(self, request: Any, response: Any) -> Any:
        """The change_state service: a transition the current state has, else success = false,
        a warning naming the state, and ``refused_transitions`` counted on /diagnostics."""
        transition = request.transition
        available = self._state_machine.available_transitions
        if transition_available(transition.label, transition.id, available):
            return self._change_state_unguarded(request, response)
        self.get_logger().warning(refusal(transition.label, transition.id,
                                          self._state_machine.current_state[1], available))
        self.diagnostics.count("refused_transitions")
        response.success = False
        return response

    # ---- hooks of the subclasses
    def configure(self) -> None:
        """Validate and build; raise :class:`ConfigError` (one line naming the key) to refuse."""

    def activate(self) -> None:
        """Start: called after :attr:`active` became true."""

    def deactivate(self) -> None:
        """Hold: called after :attr:`active` became false."""

    # ---- entities that configure creates and cleanup destroys
    def managed_publisher(self, *args: Any, **kwargs: Any) -> Any:
        publisher = self.create_publisher(*args, **kwargs)
        self._entities.append((self.destroy_publisher, publisher))
        return publisher

    def managed_subscription(self, *args: Any, **kwargs: Any) -> Any:
        subscription = self.create_subscription(*args, **kwargs)
        self._entities.append((self.destroy_subscription, subscription))
        return subscription

    def loop_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None]) -> Any:
        """A managed subscription of a loop topic that takes the serialized bytes (``raw``) and
        hands ``callback`` their :mod:`~edt_tether.protocol.cdr` record: rosidl's conversion of
        each sample into a Python message is skipped (decision and measurement:
        docs/ros.md, "What each lockstep step publishes"). Bytes that do not decode are counted
        ``undecodable_messages``, said why and dropped."""
        decoded = decoding(loop_codec(msg_type), callback,
                           lambda error: self.reject("undecodable_messages", str(error)))
        return self.managed_subscription(msg_type, topic, decoded, LOOP_SUB_QOS, raw=True)

    def managed(self, entity: Any, destroy: Callable[[Any], Any]) -> Any:
        self._entities.append((destroy, entity))
        return entity

    def release(self) -> None:
        """Destroy what :meth:`configure` built (cleanup, shutdown)."""
        for destroy, entity in reversed(self._entities):
            destroy(entity)
        self._entities.clear()
        self._gates.clear()
        self.loop_writer = None
        self.configured = self.active = False

    def only_active(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """``callback`` while the node is active; otherwise the message is counted and dropped."""

        def when_active(msg: Any) -> None:
            if self.active:
                callback(msg)
            else:
                self.diagnostics.count("inactive_drops")

        when_active.__name__ = callback.__name__
        return when_active

    # ---- the lifecycle callbacks
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self.configure()
        except ConfigError as error:
            self.release()
            self.config_error = str(error)
            if not self._starting_by_itself:  # else main() prints it: one line, exit 2
                self.get_logger().error(self.config_error)
            self.diagnostics.status(DiagnosticStatus.ERROR, self.config_error)
            return TransitionCallbackReturn.FAILURE
        self.configured = True
        self.config_error = None
        if self.diagnostics.level == DiagnosticStatus.ERROR:
            self.diagnostics.clear()
        self.diagnostics.set(lifecycle="inactive")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self.diagnostics.set(lifecycle="active")
        self.activate()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self.diagnostics.set(lifecycle="inactive")
        self.deactivate()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.release()
        self.diagnostics.set(lifecycle="unconfigured")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.active:
            self.active = False
            self.deactivate()
        self.release()
        self.diagnostics.set(lifecycle="finalized")
        return TransitionCallbackReturn.SUCCESS

    def start_by_itself(self) -> None:
        """``autostart``: configure, then activate; a refusal raises :class:`ConfigError`."""
        self._starting_by_itself = True
        try:
            self.trigger_configure()
        finally:
            self._starting_by_itself = False
        if not self.configured:
            raise ConfigError(self.config_error or f"{self.get_name()}: configure failed")
        self.trigger_activate()

    def tick(self) -> None:
        if self.loop_writer is not None:
            now = time.monotonic()
            if now - self._last_readers_wall >= self.READERS_PERIOD_S:
                self._last_readers_wall = now
                self.diagnostics.set(loop_readers=self.loop_writer.get_subscription_count())
        super().tick()


def make_executor(context: Context | None = None) -> Executor:
    """rclpy's EventsExecutor (C++), else the SingleThreadedExecutor; ``EDT_EXECUTOR=single`` forces
    the latter.

    A node's main loop wakes once per message; the SingleThreadedExecutor rebuilds its wait set
    in Python on every ``spin_once`` (~0.5 ms with a node's parameter services, action server and
    subscriptions), which bounded the lockstep loop at 330-540 steps/s; the EventsExecutor ran
    the same three nodes at 840-1150 steps/s, measured back to back.
    """
    if os.environ.get(EXECUTOR_VARIABLE, "events") != "single":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            pass
        else:
            return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def close_context(context: Context, nodes: Iterable[Node] = (), executor: Executor | None = None) -> None:
    """Tear down an in-process rclpy context now: ``executor``, ``nodes``, then the context.

    ``context.try_shutdown()`` alone leaves the DDS participant alive (its threads, sockets and
    readers) until the garbage collector frees the nodes and the context handle: measured, each
    ``run_launch`` in one process left 8 threads and 11 file descriptors behind, and the
    observer's stale readers on the same domain matched the next run's writers, which then
    delivered every sample to them too (the third run of a benchmark invocation at ~500 steps/s
    against ~1000 for the first).
    """
    if executor is not None:
        executor.shutdown(timeout_sec=1.0)
    for node in nodes:
        node.destroy_node()
    context.try_shutdown()
    context.destroy()


def run_node(factory: Callable[[], EdtNode], node_name: str, argv: list[str] | None = None) -> int:
    """``main()`` of a node: init with the package defaults, spin, exit cleanly.

    The executable's package YAML (``config/<role>.yaml`` of ``node_name``) is passed as the
    first ``--params-file`` under the wildcard key ``/**``, so it applies whatever ``-r
    __node:=`` / ``-r __ns:=`` make of the node, and the user's own files and ``-p`` overrides
    win. Returns the process exit status: 0 after Ctrl-C / SIGTERM, 2 (one line on stderr) when
    a parameter or a ROS argument is invalid at start-up.
    """
    argv = list(sys.argv if argv is None else argv)
    # SIGINT / SIGTERM only set a flag that the loop reads within one spin timeout (<= 50 ms):
    # rclpy's own handlers shut the context down under the executor (an RCLError in spin_once)
    # and re-raise KeyboardInterrupt wherever the node happens to be, e.g. in destroy_node().
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    with ExitStack() as stack:
        text = wildcard_defaults_text(node_name)
        ros_defaults: list[str] = []
        if text is not None:
            directory = stack.enter_context(tempfile.TemporaryDirectory(prefix="edt_defaults_"))
            defaults = Path(directory) / "defaults.yaml"
            defaults.write_text(text, encoding="utf-8")
            ros_defaults = ["--ros-args", "--params-file", str(defaults), "--"]
        try:
            rclpy.init(args=[argv[0], *ros_defaults, *argv[1:]],
                       signal_handler_options=SignalHandlerOptions.NO)
        except Exception as error:  # noqa: BLE001 - rcl refuses malformed ROS arguments
            text = " ".join(str(error).split())
            print(f"{node_name}: invalid ROS arguments: {text}", file=sys.stderr)
            return EXIT_CONFIG
        node: EdtNode | None = None
        try:
            node = factory()
            if isinstance(node, ManagedNode) and node.autostart:
                node.start_by_itself()
            executor = make_executor()
            executor.add_node(node)
            # rclpy.ok() (a lock and a C call, 2-3 % of a lockstep node's busy time, py-spy) is
            # asked every 0.05 s wall, not after every message: a shut-down context ends the loop
            # that much later at most (spin_once raises ExternalShutdownException before that)
            next_ok_check = 0.0
            while not stop:
                executor.spin_once(timeout_sec=node.spin_timeout_s())
                node.tick()
                now = time.monotonic()
                if now >= next_ok_check:
                    if not rclpy.ok():
                        break
                    next_ok_check = now + OK_CHECK_PERIOD_S
        except ConfigError as error:
            print(error, file=sys.stderr)
            return EXIT_CONFIG
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
    return 0
