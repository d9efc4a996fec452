"""`edt launch`: the three nodes as separate processes, one scenario, one summary.

By concern (this module keeps the run's sequence and acts on the supervision verdicts, and
re-exports the names of the others):

- :mod:`~edt_tether.tools.launch_cli`: the ``edt launch`` command line (arguments, output
  files, exit codes, messages);
- :mod:`~edt_tether.tools.scenario_files`: scenario files and their ``launch:`` mapping;
- :mod:`~edt_tether.tools.node_params`: scenario -> node parameters, checked with the nodes'
  specs before anything starts, written as ROS parameter files;
- :mod:`~edt_tether.tools.processes`: command lines, environment (discovery profile), start,
  respawn, stop;
- :mod:`~edt_tether.tools.lifecycle`: the lifecycle manager (configure, wait for readers,
  activate);
- :mod:`~edt_tether.tools.observer`: the observer node, the recorder, the result rebuilt from
  the samples;
- :mod:`edt_tether.plan`: the run plan handed to the nodes;
- :mod:`edt_tether.protocol.supervision`: the supervision policy (ROS-free): what a node's
  exit means (respawn or stop, and why), when the loop has stalled, when a kill is due.

Sequence of :func:`run_launch`:

1. the scenario (a YAML file of :meth:`Scenario.from_dict` keys; default the paper's Fig. 8
   maneuver) becomes one parameter file per node (:func:`node_parameters`,
   :func:`write_params_files`), given to the node's console script as
   ``--ros-args --params-file`` after the package's own defaults;
2. ``plant_node``, ``controller_node`` and ``actuator_node`` start as OS processes
   (:func:`start_nodes`), their output in ``<log_dir>/<node>.log``;
3. an in-process observer node subscribes to the three loop topics and /diagnostics; the
   nodes start with ``autostart: false`` and the launcher is their lifecycle manager
   (:class:`~edt_tether.tools.lifecycle.BringUp`): configure all three, wait until each node's
   loop writer has matched the next node and the launcher's observer and recorder (the nodes'
   ``loop_readers``; samples written before a match may never reach a reader) and the
   observer's subscriptions have their publishers, then activate the controller, the
   actuator and the plant. The nodes themselves never count readers;
4. every TetherState, ResistanceCommand and ActuatorState is collected until the actuator
   state of the last step arrives (or a node reports an ERROR on /diagnostics: the run's
   failure); the samples fill a :class:`~edt_tether.simulation.SimulationResult`, whose
   ``summary()`` is the JSON of ``edt simulate --json``;
5. every process is stopped (:func:`stop_nodes`: SIGINT, then SIGTERM, then SIGKILL), also on
   Ctrl-C, on SIGTERM of the launcher, on a timeout and when a node dies early.

Supervision and scheduled faults (the ``launch:`` mapping of a scenario file, see
:mod:`edt_tether.tools.faults`; ``--on-node-exit``, ``--max-respawns``, ``--kill``): a node
that exits is reported with its status in the outcome's ``events``; with ``on_node_exit:
respawn`` the controller or actuator is started again (up to ``max_respawns``), otherwise (and
always for the plant) the run ends with exit 3. Kills fire at a sim time; ``edt inject`` nodes
sit on the topics the plan names.

With ``--record FILE.mcap`` the recorder of ``edt record`` runs on the observer's node too.

Exit codes of ``edt launch``: 0 the run completed without a failure, 1 it completed with a
failure (divergence, model limit: as ``edt simulate``), 2 bad arguments or scenario (or an
unwritable ``--record`` file), 3 a node exited early (the message names it and its status),
4 timeout, 130 interrupted.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from edt_tether.contract import (
    EXIT_NODE_DIED,
    EXIT_OK,
    EXIT_RUN_FAILED,
    EXIT_TIMEOUT,
    EXIT_USAGE,
    NODE_NAMES,
    TETHER_STATE_TOPIC,
    normalize_namespace,
)
from edt_tether.protocol.supervision import (  # noqa: F401 - STALL_S, RESPAWN_GRACE_S: importable here
    RESPAWN_GRACE_S,
    STALL_S,
    Action,
    KillSchedule,
    Supervisor,
    stall_timeout_s,
)
from edt_tether.scenario import Scenario, ScenarioSetup, build
from edt_tether.simulation import SimulationResult
from edt_tether.tools.faults import LaunchPlan
from edt_tether.tools.lifecycle import BringUp, BringUpError, LifecycleClients

# The launcher by concern (issue 12); their names stay importable from here.
from edt_tether.tools.node_params import (  # noqa: F401
    COMMON_PARAMETERS,
    DEFAULT_REAL_TIME_FACTOR,
    MODES,
    check_faults,
    check_node_values,
    node_parameters,
    write_params_files,
)
from edt_tether.tools.observer import (  # noqa: F401
    WRITER_REPORTS,
    _empty_summary,
    _fill_result,
    _Observer,
    _start_recorder,
    _status_line,
    counted_topics,
    recorded_topics,
    steps_per_wall_s,
)
from edt_tether.tools.processes import (  # noqa: F401
    AUTOSTART_ARG,
    DISCOVERY_PROFILE,
    DISCOVERY_PROFILE_VARIABLE,
    MANAGED_ARGS,
    NodeProcess,
    _status_text,
    _tail,
    discovery_profile,
    node_command,
    respawn,
    ros_environment,
    start_injector,
    start_node,
    start_nodes,
    start_process,
    stop_nodes,
    stopped_processes,
)
from edt_tether.tools.scenario_files import load_launch_file, load_scenario  # noqa: F401

if TYPE_CHECKING:
    from rclpy.executors import Executor

    from edt_tether.tools.record import Recorder

DEFAULT_TIMEOUT_S = 600.0
#: Wall time between two redraws of the live status line (s).
LIVE_STATUS_PERIOD_S = 0.5
#: Longest wait for the three processes to start and match (s): imports and equilibrium
#: solves take 2-3 s per node alone, several times that on a loaded 2-core machine.
STARTUP_TIMEOUT_S = 90.0
#: After the last step (or a failure), the longest wait for the nodes' final /diagnostics and
#: every sample they report written (s): a sample dropped in a full shared-memory port is
#: resent after the writer's next heartbeat (0.1 s with DISCOVERY_PROFILE, 3 s in Fast DDS's
#: default), and the reader holds the later ones back until then (observer.py).
DRAIN_TIMEOUT_S = 5.0
#: A topic read from an injector (no step reports: observer.counted_topics) is taken to be
#: complete once no message has arrived for this long after the last step (s).
QUIET_S = 0.3
#: Messages of a failed run still in flight when the ERROR arrives get this long (s).
FAILURE_GRACE_S = 0.3
# When a run counts as stalled, what a node's exit means, when a kill is due: the policy is
# edt_tether.protocol.supervision's (ROS-free); this module acts on its verdicts.


class LaunchError(Exception):
    """The run could not complete; ``exit_code`` is what ``edt launch`` exits with.

    ``outcome``: what the launcher had collected when the run ended this way (a node died, the
    loop stalled, a timeout), its summary marked ``partial``; None if nothing had run yet."""

    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code
        self.outcome: LaunchOutcome | None = None


@dataclass
class LaunchOutcome:
    """What :func:`run_launch` returns for a run that completed (with or without failure)."""

    summary: dict[str, Any]
    result: SimulationResult
    mode: str
    #: None when the run has no wall interval (:func:`~edt_tether.tools.observer.steps_per_wall_s`).
    steps_per_s: float | None
    node_exit_codes: dict[str, int | None]
    log_dir: Path
    notes: list[str] = field(default_factory=list)
    events: list[str] = field(default_factory=list)
    """What the supervision did, in order: kills, exits, respawns (with sim time and wall time)."""

    @property
    def exit_code(self) -> int:
        return EXIT_OK if self.summary["ok"] else EXIT_RUN_FAILED


class _Supervision:
    """The running processes of one :func:`run_launch`, watched: scheduled kills, exits (respawn
    or stop, :class:`~edt_tether.protocol.supervision.Supervisor`'s verdicts), a stalled loop;
    ``events`` is what it did, in order."""

    def __init__(self, observer: _Observer, processes: list[NodeProcess], injectors: list[NodeProcess],
                 period_s: float, plan: LaunchPlan, stall_s: float, env: Mapping[str, str], log_dir: Path,
                 started: float, say: Callable[[str], None], events: list[str]) -> None:
        self.observer = observer
        self.processes = processes  # respawns replace their entries in place
        self.injectors = injectors
        self.period_s = period_s
        self.plan = plan
        self.stall_s = stall_s
        self.env = env
        self.log_dir = log_dir
        self.started = started
        self.say = say
        self.kills = KillSchedule(plan.kills, period_s)
        self.supervisor = Supervisor(plan.on_node_exit, plan.max_respawns)
        #: node name -> sim time of the kill it has been sent and whose exit is not reported yet
        self.killed: dict[str, float] = {}
        self.events = events

    def sim_now_s(self) -> float:
        return max(self.observer.newest_step, 0) * self.period_s

    def event(self, text: str) -> None:
        wall_s = time.monotonic() - self.started
        self.events.append(f"t = {self.sim_now_s():g} s (wall {wall_s:.1f} s): {text}")
        self.say(text)

    def fire_due_kills(self) -> None:
        """Kills whose sim time the newest state has reached (checked after every callback)."""
        if not self.kills:
            return
        for fault in self.kills.due(self.observer.newest_step):
            for process in self.processes:
                if process.name == fault.node and process.returncode is None:
                    try:
                        os.killpg(process.popen.pid, fault.signum)
                    except ProcessLookupError:  # it exited just now: supervise() reports that exit
                        continue
                    self.killed[fault.node] = fault.at_s
                    self.event(f"killed {fault.node} (pid {process.popen.pid}) with {fault.signal}, "
                               f"as scheduled for t = {fault.at_s:g} s")

    def supervise(self) -> None:
        """Report exits; respawn or stop (``plan.on_node_exit``): LaunchError (exit 3)."""
        for process in self.injectors:
            if process.returncode is not None:
                raise LaunchError(f"{process.name} exited early with {_status_text(process.returncode)}"
                                  f"{_tail(process)}", EXIT_NODE_DIED)
        for index, process in enumerate(self.processes):
            code = process.returncode
            if code is None:
                continue
            why = (f" (killed as scheduled for t = {self.killed.pop(process.name):g} s)"
                   if process.name in self.killed else "")
            text = f"{process.name} exited with {_status_text(code)}{why}"
            verdict = self.supervisor.node_exited(process.name, process.respawns, time.monotonic())
            if verdict.action is Action.RESPAWN:
                self.processes[index] = respawn(process, self.env, self.log_dir)
                self.event(f"{text}; respawned ({verdict.respawn_number} of {self.plan.max_respawns}, "
                           f"pid {self.processes[index].popen.pid})")
                continue
            self.event(text)
            raise LaunchError(f"{process.name} exited early with {_status_text(code)}{why} "
                              f"[{verdict.policy}] at sim time t = {self.sim_now_s():g} s{_tail(process)}",
                              EXIT_NODE_DIED)

    def check_stall(self, now: float) -> None:
        """No loop message for ``stall_s`` of wall time in a started run: LaunchError (exit 4)
        naming a stopped node."""
        observer = self.observer
        if (not observer.states or time.perf_counter() - observer.last_receipt_wall < self.stall_s
                or not self.supervisor.watching_stall(now)):
            return
        stopped = stopped_processes(self.processes + self.injectors)
        who = (", ".join(f"{p.name} (pid {p.popen.pid}) is stopped" for p in stopped) if stopped
               else "every process is running")
        raise LaunchError(f"the loop stalled at sim time t = {self.sim_now_s():g} s: no loop message for "
                          f"{self.stall_s:g} s of wall time; {who}", EXIT_TIMEOUT)


def run_launch(scenario: Scenario | ScenarioSetup | None = None, mode: str = "lockstep",
               real_time_factor: float = DEFAULT_REAL_TIME_FACTOR, timeout_s: float = DEFAULT_TIMEOUT_S,
               domain_id: int | None = None, log_dir: str | os.PathLike | None = None,
               startup_timeout_s: float = STARTUP_TIMEOUT_S,
               parameter_overrides: Mapping[str, Mapping[str, Any]] | None = None,
               progress: bool = False, record_path: str | os.PathLike | None = None,
               live_status: bool = False, plan: LaunchPlan | None = None,
               namespace: str = "/") -> LaunchOutcome:
    """Run ``scenario`` on the three nodes; see the module docstring.

    Parameters
    ----------
    scenario : the run (default: the paper's Fig. 8 maneuver), or its
        :func:`~edt_tether.scenario.build` result (saves solving its equilibria again).
    mode : ``lockstep`` or ``realtime``.
    real_time_factor : sim seconds per wall second in realtime mode.
    timeout_s : longest wall time of the whole call, start-up included (s).
    domain_id : ROS_DOMAIN_ID of the run (default: the environment's).
    log_dir : where the parameter files and the nodes' output go, and ROS_LOG_DIR of the nodes
        (default: a new directory ``edt_launch_*`` under ``$ROS_LOG_DIR``, else under the
        system's temporary directory; kept).
    startup_timeout_s : longest wait for the nodes to start and match (s).
    parameter_overrides : node name -> {dotted parameter name: value}, applied on top of the
        scenario's values (e.g. ``{"plant_node": {"clock_every_steps": 10}}``).
    progress : print start-up milestones to stderr.
    live_status : while the run goes, keep one status line on stderr (sim time, real-time
        factor, distance to the target, Res); for a terminal, not for logs.
    namespace : the run's ROS namespace: every node, the observer and the recorder resolve the
        loop topics and the action in it (the nodes' ``/clock`` is ``/<ns>/clock``, ``/diagnostics``
        stays global), so runs
        in different namespaces share a domain.
    record_path : also record the loop topics, /clock and /diagnostics to this MCAP file
        (:class:`edt_tether.tools.record.Recorder` on the observer's node; the plant waits for
        its subscriptions too). The file is finished before this returns, also on errors.
    plan : supervision policy, node parameters and scheduled faults
        (:class:`~edt_tether.tools.faults.LaunchPlan`, the ``launch:`` mapping of a scenario
        file); default: stop on any node exit, no faults. Its ``parameters`` apply before
        ``parameter_overrides``.

    Returns
    -------
    LaunchOutcome
        With the summary of ``edt simulate --json`` (plus ``mode``, ``steps_per_s``,
        ``missing_steps``) and the filled :class:`SimulationResult`.

    Raises
    ------
    ParameterError
        Invalid scenario or mode (before anything starts).
    LaunchError
        A node exited early (exit_code 3, the message names it and its status) or a timeout
        (exit_code 4). Every process is stopped before this returns or raises, also on
        KeyboardInterrupt.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from edt_tether.nodes.common import close_context, make_executor

    # A scenario with no equilibrium fails here, before any process starts.
    namespace = normalize_namespace(namespace)
    setup = scenario if isinstance(scenario, ScenarioSetup) else build(scenario or Scenario())
    scenario = setup.scenario
    plan = plan or LaunchPlan()
    observers = 1 if record_path is None else 2
    parameters = node_parameters(scenario, mode, real_time_factor)
    # The launcher activates the plant only once every loop writer has matched its readers
    # (BringUp): the plant's wait for the other links to finish matching is not needed.
    parameters["plant_node"]["start_delay_s"] = 0.0
    # the launcher's wait before it activates (BringUp), not the nodes': the next node + its observers
    expected_readers = {name: 1 + plan.observer_count(name, observers) for name in NODE_NAMES}
    for overrides in (plan.parameters, parameter_overrides or {}):
        for node_name, values in overrides.items():
            parameters[node_name].update(values)
    # what a node would refuse is refused here, before any process starts (exit 2)
    check_node_values(parameters)
    check_faults(plan, scenario)
    if log_dir is None:
        parent = os.environ.get("ROS_LOG_DIR") or None
        if parent is not None:
            os.makedirs(parent, exist_ok=True)
        log_dir = tempfile.mkdtemp(prefix="edt_launch_", dir=parent)
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    # the run's solves (equilibria, gains, the schedule), done once here for every node
    from edt_tether.plan import write_plan

    plan_path = write_plan(setup, log_dir / "run_plan.json")
    for node_name in ("plant_node", "controller_node"):
        parameters[node_name].setdefault("run_plan", str(plan_path))
    env = ros_environment(domain_id, log_dir)
    final_step = int(round(scenario.duration_s / scenario.control_period_s))
    started = time.monotonic()

    def say(text: str) -> None:
        if progress:
            print(f"edt launch: {text} ({time.monotonic() - started:.1f} s)", file=sys.stderr)

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env.get("ROS_DOMAIN_ID", "0") or 0),
               signal_handler_options=SignalHandlerOptions.NO)
    processes: list[NodeProcess] = []
    injectors: list[NodeProcess] = []
    events: list[str] = []
    recorder = None
    observer = executor = None
    processes_started = time.monotonic()
    failure: str | None = None
    notes: list[str] = []
    launch_error: LaunchError | None = None
    codes: dict[str, int | None] = {}
    try:
        observer = _Observer(context, plan.observed_topic(TETHER_STATE_TOPIC), namespace)
        if record_path is not None:
            recorder = _start_recorder(observer.node, record_path, plan, namespace)
        executor = make_executor(context)
        executor.add_node(observer.node)
        injectors = [start_injector(fault, env, log_dir, observers, namespace) for fault in plan.injections]
        processes_started = time.monotonic()
        processes = start_nodes(write_params_files(parameters, log_dir, namespace), env, log_dir,
                                {name: [*MANAGED_ARGS, *plan.remaps(name)] for name in NODE_NAMES}, namespace)
        say(f"started {', '.join(f'{p.name} (pid {p.popen.pid})' for p in processes + injectors)}; "
            f"logs in {log_dir}")
        bring_up = BringUp(LifecycleClients(observer.node, NODE_NAMES, namespace), NODE_NAMES,
                           lambda: observer.diagnostics, expected_readers,
                           lambda: not observer.unmatched_topics(), lambda: observer.errors)

        watch = _Supervision(observer, processes, injectors, scenario.control_period_s, plan,
                             stall_timeout_s(mode, scenario.control_period_s, real_time_factor),
                             env, log_dir, started, say, events)
        matched = False
        failure_wall = 0.0
        last_poll = last_status = 0.0
        while True:
            executor.spin_once(timeout_sec=0.05)
            watch.fire_due_kills()
            if not matched:
                try:
                    matched = bring_up.poll()
                except BringUpError as error:
                    raise LaunchError(str(error), EXIT_USAGE) from None
                if matched:
                    say("every loop topic matched: nodes configured, their writers matched every "
                        "reader, activated")
            now = time.monotonic()
            if now - last_poll >= 0.1:
                last_poll = now
                watch.supervise()
                if matched and failure is None:
                    watch.check_stall(now)
                if not matched and now - started > startup_timeout_s:
                    raise LaunchError(f"nodes not active after {startup_timeout_s:g} s: waiting for "
                                      f"{bring_up.waiting_for()}", EXIT_TIMEOUT)
                if live_status and matched and now - last_status >= LIVE_STATUS_PERIOD_S:
                    last_status = now
                    print("\r" + _status_line(observer, setup), end="", file=sys.stderr, flush=True)
                if now - started > timeout_s:
                    raise LaunchError(f"timeout after {timeout_s:g} s: {len(observer.applied)} of "
                                      f"{final_step + 1} steps done", EXIT_TIMEOUT)
            if failure is None and observer.errors and matched:
                node_name, failure = next(iter(observer.errors.items()))
                failure_wall = now
                say(f"{node_name} reported: {failure}")
            if final_step in observer.applied or (final_step in observer.states
                                                   and observer.plant_finished()):
                break
            if failure is not None and now - failure_wall >= FAILURE_GRACE_S:
                break
        if live_status and last_status > 0.0:
            print(file=sys.stderr)
        say("run complete; draining the last messages and the final diagnostics")
        last_step = final_step if failure is None else max(observer.applied, default=-1)
        notes.extend(_drain(observer, executor, recorder, plan, last_step))
        watch.supervise()
    except LaunchError as error:
        launch_error = error
    finally:
        if recorder is not None:
            recorder.stop()
        codes = stop_nodes(processes + injectors)
        close_context(context, [] if observer is None else [observer.node], executor)
    if launch_error is not None:
        if observer is not None and observer.states and launch_error.exit_code != EXIT_USAGE:
            # what was collected up to here, marked partial (edt launch writes it)
            launch_error.outcome = _outcome(observer, setup, mode, plan, failure or str(launch_error),
                                            codes, log_dir, notes, events, processes_started)
            launch_error.outcome.summary.update(partial=True, partial_reason=str(launch_error))
        raise launch_error
    return _outcome(observer, setup, mode, plan, failure, codes, log_dir, notes, events, processes_started)


def _drain(observer: _Observer, executor: Executor, recorder: Recorder | None, plan: LaunchPlan,
           last_step: int) -> list[str]:
    """Spin until every sample each writer reported writing up to ``last_step`` (and the nodes'
    final /diagnostics) is in, at most DRAIN_TIMEOUT_S; returns the notes of what never came.

    Samples can arrive seconds late, held behind a resent one (observer.py); silence counts
    only on a topic read from an injector (QUIET_S).
    """
    notes: list[str] = []
    deadline = time.monotonic() + DRAIN_TIMEOUT_S
    counted = counted_topics(plan)
    while True:
        # the nodes' /diagnostics can be held back as the samples are: the final ones first
        final_reports = all(observer.reported_step(node, key) >= last_step
                            for node, key in WRITER_REPORTS.values())
        waiting = observer.unreceived(counted, recorder)
        quiet = (len(counted) == len(WRITER_REPORTS)
                 or time.perf_counter() - observer.last_receipt_wall >= QUIET_S)
        if final_reports and not waiting and quiet:
            return notes
        if time.monotonic() > deadline:
            if not final_reports:
                notes.append("final /diagnostics of the nodes not received: "
                             "infeasible_command_count may be low, steps may be missing")
            if waiting:
                notes.append(f"after {DRAIN_TIMEOUT_S:g} s still not received: {'; '.join(waiting)}")
            return notes
        executor.spin_once(timeout_sec=0.01)


def _outcome(observer: _Observer, setup: ScenarioSetup, mode: str, plan: LaunchPlan, failure: str | None,
             codes: dict[str, int | None], log_dir: Path, notes: list[str], events: list[str],
             processes_started: float) -> LaunchOutcome:
    """The outcome of the samples ``observer`` collected (``failure``: the run's, if any)."""
    result, missing, first = _fill_result(observer, setup, failure, contiguous=mode == "lockstep",
                                          fill_gaps=plan.faulty)
    if missing:
        lacking = [name for name, samples in (("TetherState", observer.states),
                                              ("ResistanceCommand", observer.commands),
                                              ("ActuatorState", observer.applied)) if first not in samples]
        notes.append(f"{missing} step(s) missing from the observer's samples: step {first} has no "
                     f"{' / '.join(lacking)} (received {len(observer.states)} states, "
                     f"{len(observer.commands)} commands, {len(observer.applied)} actuator states)")
    if observer.undecodable:
        notes.append(f"{observer.undecodable} loop-topic sample(s) did not decode as their type (CDR) "
                     "and are not in the results")
    summary = result.summary() if result.time_s else _empty_summary(result)
    # The controller sends max(law, 0); the law's own minimum comes from its diagnostics, so
    # that the key means what it means for simulate().
    law_min_ohm = observer.value("controller_node", "res_u_law_min_ohm")
    if result.time_s and law_min_ohm is not None and law_min_ohm < summary["res_u_commanded_min_ohm"]:
        summary["res_u_commanded_min_ohm"] = law_min_ohm
    steps_per_s = steps_per_wall_s(len(result.time_s), result.wall_time_s)
    # process start to the first control step (the first command the observer received)
    startup_s = (None if observer.first_command_wall is None
                 else observer.first_command_wall - processes_started)
    summary.update(mode=mode, steps_per_s=steps_per_s, missing_steps=missing, events=events,
                   startup_s=startup_s, partial=False)
    return LaunchOutcome(summary, result, mode, steps_per_s, codes, log_dir, notes, events)


if __name__ == "__main__":  # ``python -m edt_tether.tools.launcher`` is ``edt launch``
    from edt_tether.tools.launch_cli import main

    sys.exit(main())
