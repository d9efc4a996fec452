"""Lockstep control steps per second over DDS against a raw rclpy relay of the same three hops.

- relay: three processes pass one message around the ring plant -> controller -> actuator ->
  plant on the loop's topics, with the loop's QoS (reliable, transient-local; the nodes' writer
  and reader depths ``LOOP_PUB_QOS`` / ``LOOP_SUB_QOS``), message types (TetherState,
  ResistanceCommand, ActuatorState), executor (``make_executor()``: rclpy's EventsExecutor, as
  the nodes; ``EDT_EXECUTOR=single`` switches both to the SingleThreadedExecutor) and main loop
  (``spin_once``); each hop only copies the step index and stamp. The ceiling of any
  three-process rclpy ring here.
- relay + extras (diagnostic only, no target): the same ring plus what ``edt launch`` adds
  around it: /clock before every state to two use_sim_time nodes and a fourth process that
  subscribes to the three loop topics (the launcher's observer).
- lockstep: the paper's Fig. 8 scenario (fl, 10 -> 50 ohm, quadrant 3, 60,000 s at a 10 s
  period: 6,001 control steps) run by ``edt launch --mode lockstep`` (:func:`run_launch`): the
  three real nodes, the ring per step plus the plant's RK4 period, the controller's exact
  Eq. (33) solve, the actuator model, the message checks and the observer.
Runs are interleaved (relay, relay + extras, lockstep, repeated), each kind on its own
ROS_DOMAIN_ID; the best of each counts. Targets (issue 3): lockstep >= 70 % of the relay rate
and >= 500 steps/s. Exit status 1 if a target is missed.

What bounds the rate. The loop is strictly sequential (one message in flight), so a step is
three hops of DDS + rclpy latency plus each node's Python work, on two cores shared by four
processes (three nodes and the observer). py-spy of every process mid-run (Fig. 8 lockstep,
EventsExecutor): per node ~40-45 % of the samples in the executor's native spin (mostly waiting
for the previous hop), 35-43 % in ``Publisher.publish`` (Fast DDS synchronous write to the next
node and to the observer), 6-7 % building and publishing /diagnostics (controller, actuator:
~80 arrays/s, reported as a bug), model + control law 5-8 % (RK4 + arc solve, Eq. (33)); the
observer spends its time in its own executor. Measured here (three invocations): relay
0.4-0.9 ms per round trip, relay + /clock + observer 0.8-1.0 ms, lockstep 1.0-1.5 ms per step:
the observer and /clock traffic explain a third to two thirds of the gap, the nodes' own
per-message Python work (checks, message construction, diagnostics, model, law) the rest.
With the SingleThreadedExecutor (``EDT_EXECUTOR=single``) the wait-set rebuild in Python on
every ``spin_once`` (~55-60 % of each node's samples) held the nodes at 330-540 steps/s; the
relay, with fewer entities per node, lost less (~1,000 against 1,250-2,400 round trips/s).
The machine is shared: other jobs change every rate here by up to 2x between runs, so compare
rates of the same invocation only.

Run: .venv/bin/python benchmarks/bench_dds_lockstep.py [--repeats N] [--relay-steps N]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: ROS_DOMAIN_IDs of this benchmark (the system tests use 50-65).
RELAY_DOMAIN_ID = 68
LOCKSTEP_DOMAIN_ID = 69
RELAY_ROLES = ("plant", "controller", "actuator")
ALL_ROLES = (*RELAY_ROLES, "observer")
#: Relay steps before the timed ones (discovery settles, caches warm up).
WARMUP_STEPS = 200
STOP_TIMEOUT_S = 10.0

BOUND = ("3 sequential hops per step: DDS publish (35-43 % of a node) + executor dispatch + the nodes' "
         "Python per message; model + control 5-8 %; 2 cores for 3 nodes + observer")


def ros_env(domain_id: int, log_dir: str) -> dict[str, str]:
    """The environment of a child process: own domain, loopback discovery, logs in ``log_dir``."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_LOG_DIR=log_dir, AMENT_PREFIX_PATH=env.get("AMENT_PREFIX_PATH", sys.prefix))
    return env


def stop(process: subprocess.Popen) -> None:
    """SIGINT to the process group, then SIGKILL if it has not ended within STOP_TIMEOUT_S."""
    if process.poll() is None:
        try:
            os.killpg(process.pid, signal.SIGINT)
            process.wait(STOP_TIMEOUT_S)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass
    if process.poll() is None:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        process.wait()


# --------------------------------------------------------------------------------- relay

def relay_role(role: str, steps: int, extras: bool) -> int:
    """One process of the relay ring; the plant prints ``{"steps": N, "wall_s": T}`` when done.

    ``extras``: the plant also publishes /clock before each state, controller and actuator use
    sim time (so they take every /clock), and an ``observer`` process subscribes to the three
    loop topics, as in ``edt launch``.
    """
    import rclpy
    from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
    from edt_tether.nodes.common import (
        ACTUATOR_STATE_TOPIC,
        CLOCK_QOS,
        CLOCK_TOPIC,
        LOOP_PUB_QOS,
        LOOP_SUB_QOS,
        OBSERVER_QOS,
        RESISTANCE_COMMAND_TOPIC,
        TETHER_STATE_TOPIC,
        make_executor,
    )
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    rclpy.init()
    sim_time = [Parameter("use_sim_time", value=True)] if extras and role != "plant" else []
    node = Node(f"relay_{role}", parameter_overrides=sim_time)
    done: dict[str, float] = {}
    if role == "plant":
        state_pub = node.create_publisher(TetherState, TETHER_STATE_TOPIC, LOOP_PUB_QOS)
        clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS) if extras else None
        started = [0.0]

        def publish_state(step: int) -> None:
            msg = TetherState(x_m=1.0, y_m=-1.0, step=step)
            msg.header.stamp.sec = step
            if clock_pub is not None:
                clock_pub.publish(Clock(clock=msg.header.stamp))
            state_pub.publish(msg)

        def on_actuator(msg: ActuatorState) -> None:
            if msg.step == WARMUP_STEPS:
                started[0] = time.perf_counter()
            if msg.step == WARMUP_STEPS + steps:
                done.update(steps=steps, wall_s=time.perf_counter() - started[0])
            else:
                publish_state(msg.step + 1)

        actuator_sub = node.create_subscription(ActuatorState, ACTUATOR_STATE_TOPIC, on_actuator,
                                                LOOP_SUB_QOS)

        def matched() -> bool:
            readers = 2 if extras else 1
            return (state_pub.get_subscription_count() >= readers and actuator_sub.get_publisher_count() >= 1
                    and node.count_publishers(RESISTANCE_COMMAND_TOPIC) >= 1
                    and node.count_subscribers(RESISTANCE_COMMAND_TOPIC) >= readers
                    and node.count_subscribers(ACTUATOR_STATE_TOPIC) >= readers)
    elif role == "controller":
        command_pub = node.create_publisher(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, LOOP_PUB_QOS)

        def on_state(msg: TetherState) -> None:
            command = ResistanceCommand(res_u_ohm=50.0, step=msg.step)
            command.header = msg.header
            command_pub.publish(command)

        node.create_subscription(TetherState, TETHER_STATE_TOPIC, on_state, LOOP_SUB_QOS)
    elif role == "observer":
        for msg_type, topic in ((TetherState, TETHER_STATE_TOPIC),
                                (ResistanceCommand, RESISTANCE_COMMAND_TOPIC),
                                (ActuatorState, ACTUATOR_STATE_TOPIC)):
            node.create_subscription(msg_type, topic, lambda _msg: None, OBSERVER_QOS)
    else:
        actuator_pub = node.create_publisher(ActuatorState, ACTUATOR_STATE_TOPIC, LOOP_PUB_QOS)

        def on_command(msg: ResistanceCommand) -> None:
            state = ActuatorState(res_u_commanded_ohm=msg.res_u_ohm, res_u_applied_ohm=msg.res_u_ohm,
                                  step=msg.step)
            state.header = msg.header
            actuator_pub.publish(state)

        node.create_subscription(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, on_command, LOOP_SUB_QOS)

    executor = make_executor()  # the nodes' executor (EventsExecutor unless EDT_EXECUTOR=single)
    executor.add_node(node)
    running = role != "plant"
    try:
        while rclpy.ok() and not done:
            executor.spin_once(timeout_sec=0.05)
            if not running and matched():
                running = True
                publish_state(0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if done:
        print(json.dumps(done), flush=True)
    return 0


def run_relay(steps: int, log_dir: str, extras: bool = False) -> float:
    """Relay round trips per second (three processes, one message in flight)."""
    env = ros_env(RELAY_DOMAIN_ID, log_dir)
    processes = []
    roles = RELAY_ROLES + (("observer",) if extras else ())
    try:
        for role in roles:
            processes.append(subprocess.Popen(
                [sys.executable, __file__, "--relay-role", role, "--relay-steps", str(steps),
                 *(["--relay-extras"] if extras else [])],
                env=env, stdout=subprocess.PIPE, text=True, start_new_session=True))
        out, _ = processes[0].communicate(timeout=120.0)
    finally:
        for process in processes:
            stop(process)
    if processes[0].returncode != 0 or not out.strip():
        raise RuntimeError(f"relay plant exited with {processes[0].returncode} and no result")
    result = json.loads(out.strip().splitlines()[-1])
    return result["steps"] / result["wall_s"]


def _rates(rates: list[float]) -> str:
    return "/".join(f"{rate:.0f}" for rate in rates)


# ------------------------------------------------------------------------------ lockstep

def run_lockstep(log_dir: str) -> tuple[float, dict]:
    """Control steps per second of ``edt launch --mode lockstep`` on the Fig. 8 scenario.

    The rate is 0 for a run that is not complete (a failure, or steps missing in the record):
    it did not do the work the rate is about.
    """
    from edt_tether.scenario import Scenario
    from edt_tether.tools.launcher import run_launch

    scenario = Scenario()
    outcome = run_launch(scenario, mode="lockstep", domain_id=LOCKSTEP_DOMAIN_ID, log_dir=log_dir,
                         timeout_s=300.0)
    steps = int(round(scenario.duration_s / scenario.control_period_s)) + 1
    summary = outcome.summary
    if not summary["ok"] or summary["steps"] != steps or summary["missing_steps"]:
        print(f"  lockstep run incomplete: {summary['steps']} steps recorded, "
              f"{summary['missing_steps']} missing, failure {summary['failure']!r}, notes {outcome.notes}",
              file=sys.stderr)
        return 0.0, summary
    # The observer's wall time from the first TetherState to the last ActuatorState.
    return steps / outcome.result.wall_time_s, summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--relay-steps", type=int, default=6000, help="timed relay round trips")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each side; the best counts")
    parser.add_argument("--relay-role", choices=ALL_ROLES, help=argparse.SUPPRESS)
    parser.add_argument("--relay-extras", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.relay_role:
        return relay_role(args.relay_role, args.relay_steps, args.relay_extras)
    relay_runs, extras_runs, lockstep_runs = [], [], []
    with tempfile.TemporaryDirectory(prefix="bench_dds_") as log_dir:
        # Interleaved, so that a load change on the shared machine hits every kind of run alike.
        for repeat in range(args.repeats):
            relay_runs.append(run_relay(args.relay_steps, log_dir))
            extras_runs.append(run_relay(args.relay_steps, log_dir, extras=True))
            lockstep_runs.append(run_lockstep(str(Path(log_dir) / f"lockstep{repeat}")))
    relay, extras = max(relay_runs), max(extras_runs)
    lockstep, summary = max(lockstep_runs, key=lambda run: run[0])
    ratio = lockstep / relay
    print(f"Fig. 8 lockstep over DDS vs a raw rclpy relay of the same three hops, best of {args.repeats} "
          f"(all runs: relay {_rates(relay_runs)}, lockstep {_rates([r for r, _ in lockstep_runs])})")
    print(f"  raw relay (3 processes, ring):              {relay:8.0f} round trips/s")
    print(f"  relay + /clock + observer (diagnostic):     {extras:8.0f} round trips/s")
    print(f"  lockstep (edt launch, 3 nodes + observer):  {lockstep:8.0f} steps/s "
          f"({summary['steps']} steps recorded, {summary['missing_steps']} missing)")
    print(f"  ratio lockstep / relay:                     {100.0 * ratio:8.1f} %")
    print(f"  bound: {BOUND}")
    checks = {"a lockstep run complete (every step recorded)": lockstep > 0.0,
              "lockstep >= 70 % of the relay": ratio >= 0.70, "lockstep >= 500 steps/s": lockstep >= 500.0}
    for name, passed in checks.items():
        print(f"  {'PASS' if passed else 'FAIL'}  {name}")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
