"""Harness of the system tests: real node processes on real DDS, isolated and always cleaned up.

The fixtures that use it are in conftest.py (``ros``: one isolated graph per test).

Isolation
- every test holds its own ROS_DOMAIN_ID of [71, 93) for its whole run (:class:`DomainLease`:
  a lock file per domain, shared by every pytest process of the machine), so parallel workers
  and parallel runs never share a graph;
- discovery stays on loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), ROS logs go to the
  test's tmp_path, node output to files there (printed when a test fails).

Clean-up
- each process starts in its own session (process group) with an environment tag
  ``EDT_SYSTEM_TEST_TAG``; the finalizer sends SIGINT to each group, then SIGKILL after a
  grace period, then SIGKILL to any process still carrying the tag (grandchildren that left
  the group), and fails the test if one is left after that. A session finalizer checks the
  whole machine for tags of this pytest process.

The test process talks to the nodes through :class:`RosProbe`: an rclpy node in its own
context (same domain), spun in a background thread, with helpers to record topics, publish,
call services and actions with timeouts.
"""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    DIAGNOSTICS_QOS,
    DIAGNOSTICS_TOPIC,
    LOOP_QOS,
    OBSERVER_QOS,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    close_context,
)
from edt_tether.tools import launcher
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

#: The system tests' domains: [71, 93), clear of the benchmarks' (68-70, 93), docker's (42) and
#: the 50-65 that earlier versions of this harness drew from without locks.
DOMAIN_BASE = 71
DOMAIN_COUNT = 22
#: One lock file per domain (and the counter), shared by every pytest process of the machine.
DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / "edt_ros_domains"
TAG_VARIABLE = "EDT_SYSTEM_TEST_TAG"
#: Grace period between SIGINT and SIGKILL of a node's process group.
STOP_GRACE_S = 5.0
#: Longest wait for a node to start (imports, equilibrium solves) and for the graph to match.
START_TIMEOUT_S = 30.0


def tagged_pids(tag_prefix: str) -> list[int]:
    """PIDs of live processes whose environment holds ``TAG_VARIABLE=<tag_prefix>...``."""
    needle = f"{TAG_VARIABLE}={tag_prefix}".encode()
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as handle:
                environ = handle.read()
            with open(f"/proc/{entry}/stat", "rb") as handle:
                state = handle.read().rsplit(b")", 1)[1].split()[0]
        except OSError:
            continue
        if state != b"Z" and any(item.startswith(needle) for item in environ.split(b"\0")):
            found.append(int(entry))
    return found


class DomainLease:
    """A ROS_DOMAIN_ID that no other live test on this machine holds, until :meth:`release`.

    Each domain of the range has a lock file in :data:`DOMAIN_LOCK_DIR`; a test holds an
    exclusive ``flock`` on its domain's file for its whole run (the kernel releases it if the
    process dies). The search starts at a machine-wide counter, so consecutive tests get
    different domains. A counter alone (``count % 16``) gave a domain still in use to a new test
    once 16 others had started meanwhile (a long test on one xdist worker, short ones on the
    other), and each xdist run had a counter of its own: two tests in one domain configured
    each other's nodes ("plant_node refused to configure") and read each other's samples.
    """

    #: The domains this process holds now: a :class:`RosTestBed` runs only in one of them.
    held: ClassVar[set[int]] = set()

    def __init__(self, timeout_s: float = 600.0) -> None:
        DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
        with open(DOMAIN_LOCK_DIR / "counter", "a+", encoding="ascii") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            handle.seek(0)
            text = handle.read().strip()
            start = int(text) if text.isdigit() else 0
            handle.seek(0)
            handle.truncate()
            handle.write(str(start + 1))
        deadline = time.monotonic() + timeout_s
        while True:
            for offset in range(DOMAIN_COUNT):
                domain_id = DOMAIN_BASE + (start + offset) % DOMAIN_COUNT
                handle = open(DOMAIN_LOCK_DIR / f"domain_{domain_id}.lock", "a")  # noqa: SIM115 - held
                try:
                    fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    handle.close()
                    continue
                self.domain_id, self._handle = domain_id, handle
                DomainLease.held.add(domain_id)
                return
            if time.monotonic() > deadline:
                raise RuntimeError(f"no free ROS domain in [{DOMAIN_BASE}, {DOMAIN_BASE + DOMAIN_COUNT}) "
                                   f"after {timeout_s:g} s (lock files in {DOMAIN_LOCK_DIR})")
            time.sleep(0.1)

    def release(self) -> None:
        DomainLease.held.discard(self.domain_id)
        self._handle.close()


@dataclass
class NodeProcess:
    name: str
    popen: subprocess.Popen
    stdout_path: Path
    stderr_path: Path

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stderr(self) -> str:
        return self.stderr_path.read_text(encoding="utf-8", errors="replace")


class Processes:
    """Starts processes in their own sessions with the test's environment; ends them all."""

    def __init__(self, env: dict[str, str], out_dir: Path, tag: str) -> None:
        self.env = env
        self.out_dir = out_dir
        self.tag = tag
        self.started: list[NodeProcess] = []

    def start(self, name: str, argv: Sequence[str]) -> NodeProcess:
        stdout_path = self.out_dir / f"{name}.stdout"
        stderr_path = self.out_dir / f"{name}.stderr"
        with open(stdout_path, "wb") as out, open(stderr_path, "wb") as err:
            popen = subprocess.Popen(list(argv), env=self.env, stdout=out, stderr=err,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
        process = NodeProcess(name, popen, stdout_path, stderr_path)
        self.started.append(process)
        return process

    def start_node(self, node_name: str, params_file: Path | None = None,
                   extra: Sequence[str] = ()) -> NodeProcess:
        """A node's console script (as ``edt launch`` starts it), with a params file and ROS args."""
        return self.start(node_name, launcher.node_command(node_name, params_file, extra))

    def stop_all(self) -> list[int]:
        """SIGINT every group, SIGKILL after the grace period; PIDs still alive afterwards."""
        for process in self.started:
            _signal_group(process.popen, signal.SIGINT)
        deadline = time.monotonic() + STOP_GRACE_S
        for process in self.started:
            try:
                process.popen.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for process in self.started:
            _signal_group(process.popen, signal.SIGKILL)
            if process.popen.poll() is None:
                process.popen.wait(STOP_GRACE_S)
        for pid in tagged_pids(self.tag):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.1)
        return tagged_pids(self.tag)

    def output(self) -> str:
        parts = []
        for process in self.started:
            for label, path in (("stdout", process.stdout_path), ("stderr", process.stderr_path)):
                text = path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""
                if text.strip():
                    parts.append(f"----- {process.name} {label} (exit {process.popen.poll()})\n"
                                 f"{text[-4000:]}")
        return "\n".join(parts)


def _signal_group(popen: subprocess.Popen, signum: int) -> None:
    """Signal the process group led by ``popen`` (its own session), if any member is left."""
    try:
        os.killpg(popen.pid, signum)
    except (ProcessLookupError, PermissionError):
        pass


class RosProbe:
    """The test's own rclpy node in the test's domain, spun in a background thread."""

    def __init__(self, domain_id: int, name: str = "system_test_probe") -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: dict[str, list[Any]] = {}
        self.latest_diagnostics: dict[str, dict[str, str]] = {}
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except (ExternalShutdownException, RuntimeError):
            pass

    def close(self) -> None:
        self.context.try_shutdown()  # ends the spin thread's loop
        self._thread.join(5.0)
        close_context(self.context, [self.node], self.executor)

    def record(self, topic: str, msg_type: type) -> list[Any]:
        """Keep every message of ``topic`` in the returned list.

        With the collectors' QoS (reliable, transient-local, deep history): the probe shares two
        cores with three nodes, and with a loop reader's depth a late take would overwrite
        samples (the test would see fewer steps than were published).
        """
        messages = self.received.setdefault(topic, [])
        self.node.create_subscription(msg_type, topic, messages.append, OBSERVER_QOS)
        return messages

    def watch_diagnostics(self) -> dict[str, dict[str, str]]:
        """Latest /diagnostics values (key -> text) of each node, by node name."""
        def on_array(array: DiagnosticArray) -> None:
            for status in array.status:
                values = {kv.key: kv.value for kv in status.values}
                values["level"] = str(diagnostic_level(status.level))
                values["message"] = status.message
                self.latest_diagnostics[status.name] = values

        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_array, DIAGNOSTICS_QOS)
        return self.latest_diagnostics

    def publisher(self, topic: str, msg_type: type, qos: Any = None):
        return self.node.create_publisher(msg_type, topic, qos or LOOP_QOS)

    #: Sends of one request: a response is lost when the server's reply writer has not matched
    #: the client's reply reader yet (rmw_fastrtps waits for that only briefly before dropping
    #: the response, ros2/rmw_fastrtps#390); seen in 1 of ~6 runs of the install-tree test.
    CALL_ATTEMPTS = 3

    def call(self, srv_type: type, name: str, request: Any, timeout_s: float = 10.0) -> Any:
        """Call a service and return its response; fails the test on a timeout.

        Only for idempotent requests (parameters): an unanswered request is sent again, up to
        :attr:`CALL_ATTEMPTS` times; the first send waits half of ``timeout_s`` (a parameter
        callback may solve an equilibrium), the others share the rest."""
        client = self.node.create_client(srv_type, name)
        try:
            assert client.wait_for_service(timeout_sec=timeout_s), f"service {name} not available"
            retries = self.CALL_ATTEMPTS - 1
            waits = [timeout_s / 2.0] + [timeout_s / 2.0 / retries] * retries
            for wait_s in waits:
                future = client.call_async(request)
                done = threading.Event()
                future.add_done_callback(lambda _f, event=done: event.set())
                if done.wait(wait_s):
                    return future.result()
                client.remove_pending_request(future)
            raise AssertionError(f"timed out after {timeout_s:g} s ({self.CALL_ATTEMPTS} sends) waiting "
                                 f"for the response of {name}")
        finally:
            self.node.destroy_client(client)

    def set_parameters(self, node_name: str, values: dict[str, Any], timeout_s: float = 10.0) -> list:
        """``/<node>/set_parameters`` with ``values``: the list of SetParametersResult."""
        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg() for name, value in values.items()])
        return self.call(SetParameters, f"/{node_name}/set_parameters", request, timeout_s).results

    def get_parameters(self, node_name: str, names: Sequence[str], timeout_s: float = 10.0) -> list:
        """``/<node>/get_parameters``: the ParameterValue messages of ``names``."""
        request = GetParameters.Request(names=list(names))
        return self.call(GetParameters, f"/{node_name}/get_parameters", request, timeout_s).values

    @staticmethod
    def wait_future(future: Any, timeout_s: float, what: str) -> Any:
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        assert done.wait(timeout_s), f"timed out after {timeout_s:g} s waiting for {what}"
        return future.result()

    def send_goal(self, client: Any, goal: Any, timeout_s: float, what: str,
                  feedback_callback: Callable[[Any], None] | None = None) -> Any:
        """``client.send_goal_async(goal)`` run by the spin thread; the goal's handle once the
        server answered.

        rclpy's ActionClient (Jazzy) registers a goal's future only after it sent the request,
        without a lock: a response that the spin thread takes in between is dropped as
        "unexpected" and the future never completes (seen once in a fresh clone's CI, a rejection
        answered within 1 ms). Sent from the spin thread, the response can only be taken later.
        """
        sending = self.executor.create_task(
            lambda: client.send_goal_async(goal, feedback_callback=feedback_callback))
        future = self.wait_future(sending, timeout_s, f"the {what} goal sent")
        return self.wait_future(future, timeout_s, f"the response to the {what} goal")


def diagnostic_level(level: bytes | int) -> int:
    """A DiagnosticStatus level (rclpy gives a 1-byte ``bytes``) as an int: 0 OK, 1 WARN, 2 ERROR."""
    return int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)


OK_LEVEL, WARN_LEVEL, ERROR_LEVEL = (diagnostic_level(level) for level in (
    DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR))


def wait_until(predicate: Callable[[], bool], timeout_s: float, what: str,
               processes: Processes | None = None) -> None:
    """Poll ``predicate`` every 10 ms; fail naming ``what`` (and any dead node) on timeout."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if processes is not None:
            dead = [p for p in processes.started if not p.alive()]
            assert not dead, (f"while waiting for {what}: {dead[0].name} exited with "
                              f"{dead[0].popen.returncode}: {dead[0].stderr()[-2000:]}")
        assert time.monotonic() < deadline, f"timed out after {timeout_s:g} s waiting for {what}"
        time.sleep(0.01)


def wait_for_step(samples: Sequence[Any], step: int, what: str, processes: Processes | None = None,
                  timeout_s: float = 10.0) -> None:
    """Wait until a recorded sample of ``step`` is in ``samples`` (a probe's ``record`` list).

    After the plant's ``finished`` on /diagnostics, not before it: the two are separate writers,
    and a probe whose process was short of CPU gets a writer's samples resent after its next
    heartbeat, the later ones held back until then (tools/observer.py; seen: 1431 of 2001
    states when ``finished`` arrived). In-order delivery: once ``step`` is in, so are the
    earlier ones."""
    wait_until(lambda: any(m.step == step for m in samples), timeout_s, what, processes)


def write_params_files(directory: Path, scenario: Any, plant: dict[str, Any] | None = None,
                       controller: dict[str, Any] | None = None,
                       actuator: dict[str, Any] | None = None) -> dict[str, Path]:
    """Node name -> params file giving the node the values of ``scenario`` (as ``edt launch``).

    ``plant`` / ``controller`` / ``actuator`` add or override node-specific values (dotted names).
    """
    parameters = launcher.node_parameters(scenario)
    for node_name, extra in (("plant_node", plant), ("controller_node", controller),
                             ("actuator_node", actuator)):
        parameters[node_name].update(extra or {})
    return launcher.write_params_files(parameters, directory)


class RosTestBed:
    """What a system test gets: its domain, environment, processes and probes.

    ``env`` is the parent environment with the test's domain, loopback discovery, ROS logs
    under ``tmp_path`` and the tag. :meth:`close` ends probes and processes and returns the
    PIDs of any tagged process still alive.
    """

    def __init__(self, domain_id: int, tmp_path: Path, tag: str) -> None:
        if domain_id not in DomainLease.held:
            # test_recording.py once ran in fixed domains 71-74, inside the leased range: a
            # leased test given one of them read the recorder test's samples and it read theirs
            raise ValueError(f"domain {domain_id} is not leased by this process: take a DomainLease "
                             f"(the ros fixture does), held now: {sorted(DomainLease.held)}")
        log_dir = tmp_path / "ros_log"
        log_dir.mkdir(exist_ok=True)
        env = dict(os.environ)
        for key in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS", "FASTRTPS_DEFAULT_PROFILES_FILE"):
            env.pop(key, None)
        # the launcher's discovery profile, as edt launch gives its nodes (see conftest.py)
        env[launcher.DISCOVERY_PROFILE_VARIABLE] = str(launcher.discovery_profile(tmp_path))
        env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_LOG_DIR=str(log_dir), AMENT_PREFIX_PATH=env.get("AMENT_PREFIX_PATH", sys.prefix),
                   PYTHONUNBUFFERED="1", **{TAG_VARIABLE: tag})
        self.domain_id = domain_id
        self.tag = tag
        self.tmp_path = tmp_path
        self.env = env
        self.processes = Processes(env, tmp_path, tag)
        self._probes: list[RosProbe] = []

    def probe(self, name: str = "system_test_probe") -> RosProbe:
        probe = RosProbe(self.domain_id, name)
        self._probes.append(probe)
        return probe

    def close(self) -> list[int]:
        for probe in self._probes:
            probe.close()
        return self.processes.stop_all()


def stand_in_for_plant_peers(probe: RosProbe) -> tuple[list[Any], Any]:
    """Make ``probe`` the rest of a lone plant's loop: state reader, command writer and reader,
    actuator-state writer and reader (the plant steps once it sees them all).

    Returns the recorded TetherStates and the ActuatorState publisher.
    """
    states = probe.record(TETHER_STATE_TOPIC, TetherState)
    probe.record(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
    probe.publisher(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
    probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)
    return states, probe.publisher(ACTUATOR_STATE_TOPIC, ActuatorState)


@dataclass
class Loop:
    """The three nodes of one run and the probe recording the loop's topics."""

    probe: RosProbe
    plant: NodeProcess
    controller: NodeProcess
    actuator: NodeProcess
    states: list[Any]
    commands: list[Any]
    actuator_states: list[Any]
    diagnostics: dict[str, dict[str, str]]

    @property
    def nodes(self) -> tuple[NodeProcess, NodeProcess, NodeProcess]:
        return self.plant, self.controller, self.actuator


def start_loop(bed: RosTestBed, scenario: Any, plant: dict[str, Any] | None = None,
               controller: dict[str, Any] | None = None,
               actuator: dict[str, Any] | None = None) -> Loop:
    """Start plant, controller and actuator for ``scenario``; the probe records all loop topics.

    The probe takes the launcher's place as the nodes' lifecycle manager and observer: the
    nodes start with ``autostart: false``, and :func:`bring_up` activates them once every loop
    writer has matched the probe too, so the probe sees every step from step 0.
    """
    probe = bed.probe()
    states = probe.record(TETHER_STATE_TOPIC, TetherState)
    commands = probe.record(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
    actuator_states = probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)
    diagnostics = probe.watch_diagnostics()
    params = write_params_files(bed.tmp_path, scenario, plant, controller, actuator)
    nodes = [bed.processes.start_node(name, params[name], launcher.MANAGED_ARGS)
             for name in launcher.NODE_NAMES]
    bring_up(probe, diagnostics, bed.processes)
    return Loop(probe, *nodes, states, commands, actuator_states, diagnostics)


def bring_up(probe: RosProbe, diagnostics: dict[str, dict[str, str]], processes: Processes,
             names: Sequence[str] = launcher.NODE_NAMES, observers: int | dict[str, int] = 1,
             timeout_s: float = START_TIMEOUT_S) -> None:
    """Configure and activate ``names`` (started with ``autostart: false``) through their
    lifecycle services, as ``edt launch`` does, once each loop writer has matched the next node
    and ``observers`` readers of the probe (per node, or the same for each); ``diagnostics`` is the probe's
    :meth:`RosProbe.watch_diagnostics`."""
    from edt_tether.tools.lifecycle import BringUp, LifecycleClients

    clients = LifecycleClients(probe.node, names)
    counts = observers if isinstance(observers, dict) else dict.fromkeys(names, observers)
    manager = BringUp(clients, names, lambda: diagnostics, {name: 1 + counts.get(name, 0) for name in names})
    wait_until(manager.poll, timeout_s, "the lifecycle bring-up", processes)
