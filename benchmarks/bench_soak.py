"""Realtime soak: do the three nodes' memory or the loop latency grow over a long run? (issue 5)

The three nodes run as ``edt launch --mode realtime`` starts them (launcher API:
``node_parameters`` / ``write_params_files`` / ``start_nodes``) with the Fig. 8 settings (fl,
quadrant 3, 10 s period) holding the 10 ohm equilibrium, at ``--real-time-factor`` (default
1000: 100 control steps per wall second), with a duration that outlasts the soak. This process
is the plant's one observer and flies the Fig. 8 maneuver back and forth through the
controller's /maneuver action: 10 -> 50 ohm, then 50 -> 10 ohm, ... (30,000 s reference +
30,000 s settle: one goal per 60 s of wall time at the default factor; each goal solves a new
equilibrium and reference), the next goal once the previous one has its result. The run starts
by holding the 10 ohm equilibrium so that every goal begins near an equilibrium, as the paper's
maneuvers do.

Sampled every ``--sample-s`` wall seconds: each node's VmRSS (/proc/PID/status). Measured for
every step: the loop latency, wall time from this process receiving TetherState k to receiving
ActuatorState k (controller + actuator + two DDS hops, as seen by one observer).
Reported per window of ``--window-s``: latency p50 / p99 / max and each node's RSS; overall:
start / warm-up / end RSS per node and the RSS slope after warm-up (least squares, kB/min).

Verdict (the first window is the warm-up and the baseline; exit status 1 on FAIL):
- memory: each node's RSS at the end <= (1 + RSS_GROWTH_LIMIT) x its RSS at the end of the
  warm-up window, i.e. < 5 % growth; and, when at least SLOPE_MIN_SPAN_S of samples follow the
  warm-up (shorter spans are dominated by allocator steps), a slope < RSS_SLOPE_LIMIT_KB_MIN;
- latency: p99 of the last window <= LATENCY_P99_FACTOR x p99 of the first full window after
  warm-up + LATENCY_P99_MARGIN_S (the machine is shared: other jobs move the latency);
- the loop kept running: every window has latency samples, no node exited.

Run: .venv/bin/python benchmarks/bench_soak.py [--minutes 20] [--window-s 60] [--domain-id 101]
(validation on the shared machine: --minutes 2 --window-s 30)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from edt_tether.scenario import Scenario
from edt_tether.tools import launcher

#: A ROS_DOMAIN_ID of its own (the system tests use 71-92, bench_dds_lockstep 68-70).
DOMAIN_ID = 101
RSS_GROWTH_LIMIT = 0.05
RSS_SLOPE_LIMIT_KB_MIN = 250.0
SLOPE_MIN_SPAN_S = 300.0
LATENCY_P99_FACTOR = 2.0
LATENCY_P99_MARGIN_S = 0.005
#: Each goal: reference time and the /maneuver targets it alternates between (ohm).
MANEUVER_TIME_S = 30000.0
TARGETS_OHM = (50.0, 10.0)
START_TIMEOUT_S = 90.0


def rss_kb(pid: int) -> int:
    """VmRSS of a process (kB), from /proc/PID/status."""
    with open(f"/proc/{pid}/status", encoding="ascii") as handle:
        for line in handle:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError(f"no VmRSS in /proc/{pid}/status")


def percentile(values: list[float], fraction: float) -> float:
    """Nearest-rank percentile (``fraction`` in [0, 1]) of a non-empty list."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(fraction * len(ordered)) - 1))]


def slope_per_min(times_s: list[float], values: list[float]) -> float:
    """Least-squares slope of ``values`` against ``times_s``, per minute."""
    if len(times_s) < 2:
        return 0.0
    return statistics.linear_regression(times_s, values).slope * 60.0


@dataclass
class Window:
    start_s: float
    latencies_s: list[float] = field(default_factory=list)
    rss_kb: dict[str, int] = field(default_factory=dict)
    steps: int = 0


class Observer:
    """Records the loop latency per step and drives the /maneuver goals."""

    def __init__(self, node, window: Window) -> None:
        from edt_interfaces.action import Maneuver
        from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
        from edt_tether.nodes.common import (
            ACTUATOR_STATE_TOPIC,
            LOOP_SUB_QOS,
            RESISTANCE_COMMAND_TOPIC,
            TETHER_STATE_TOPIC,
        )
        from rclpy.action import ActionClient

        self.window = window
        self.last_step = -1
        self._state_wall: dict[int, float] = {}
        node.create_subscription(TetherState, TETHER_STATE_TOPIC, self._on_state, LOOP_SUB_QOS)
        node.create_subscription(ActuatorState, ACTUATOR_STATE_TOPIC, self._on_actuator_state, LOOP_SUB_QOS)
        # The plant waits for its observer on every loop topic.
        node.create_subscription(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, lambda _msg: None, LOOP_SUB_QOS)
        self._goal_type = Maneuver.Goal
        self._client = ActionClient(node, Maneuver, "/maneuver")
        self._goal_future = None
        self._result_future = None
        self.goals: list[dict] = []

    def _on_state(self, msg) -> None:
        self._state_wall[msg.step] = time.monotonic()
        self.last_step = max(self.last_step, msg.step)

    def _on_actuator_state(self, msg) -> None:
        sent = self._state_wall.pop(msg.step, None)
        if sent is not None:
            self.window.latencies_s.append(time.monotonic() - sent)
            self.window.steps += 1
        for step in [s for s in self._state_wall if s < msg.step - 1000]:
            del self._state_wall[step]  # states whose actuator state never came

    def drive_goals(self) -> None:
        """Goal sent -> accepted -> result -> next goal; never blocks (called from the spin loop)."""
        if self._goal_future is not None:
            if not self._goal_future.done():
                return
            handle, self._goal_future = self._goal_future.result(), None
            if handle.accepted:
                self._result_future = handle.get_result_async()
            else:
                self.goals[-1]["accepted"] = False
            return
        if self._result_future is not None:
            if not self._result_future.done():
                return
            result, self._result_future = self._result_future.result().result, None
            self.goals[-1].update(success=result.success, final_error_m=result.final_error_m)
        if not self._client.server_is_ready() or any(g.get("accepted") is False for g in self.goals):
            return
        target = TARGETS_OHM[len(self.goals) % len(TARGETS_OHM)]
        self.goals.append({"target_res_u_ohm": target, "sent_at_step": self.last_step})
        self._goal_future = self._client.send_goal_async(self._goal_type(
            target_res_u_ohm=target, quadrant=3, maneuver_time_s=MANEUVER_TIME_S, controller="fl"))


def run(args: argparse.Namespace) -> dict:
    from edt_tether.nodes.common import make_executor
    from edt_tether.tools.graph import graph_node

    duration_s = (args.minutes * 60.0 + 2 * START_TIMEOUT_S) * args.real_time_factor
    scenario = Scenario(to_res_u_ohm=TARGETS_OHM[-1], duration_s=duration_s)
    log_dir = Path(tempfile.mkdtemp(prefix="edt_soak_"))
    env = launcher.ros_environment(args.domain_id, log_dir)
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_LOG_DIR=env["ROS_LOG_DIR"],
                      ROS_AUTOMATIC_DISCOVERY_RANGE=env["ROS_AUTOMATIC_DISCOVERY_RANGE"])
    parameters = launcher.node_parameters(scenario, "realtime", args.real_time_factor)
    files = launcher.write_params_files(parameters, log_dir)
    windows: list[Window] = []
    rss_samples: dict[str, list[tuple[float, int]]] = {}
    processes = launcher.start_nodes(files, env, log_dir)
    try:
        with graph_node("soak") as node:
            executor = make_executor(context=node.context)
            executor.add_node(node)
            window = Window(0.0)
            observer = Observer(node, window)
            deadline = time.monotonic() + START_TIMEOUT_S
            while observer.window.steps == 0:
                executor.spin_once(timeout_sec=0.05)
                dead = [p.name for p in processes if p.returncode is not None]
                if dead or time.monotonic() > deadline:
                    raise RuntimeError(f"the loop did not start (exited: {dead}; logs in {log_dir})")
            start = time.monotonic()
            window.start_s, window.latencies_s, window.steps = 0.0, [], 0
            windows.append(window)
            next_sample = start
            end = start + args.minutes * 60.0
            while (now := time.monotonic()) < end:
                executor.spin_once(timeout_sec=0.01)
                if args.maneuvers:
                    observer.drive_goals()
                if now >= next_sample:
                    next_sample += args.sample_s
                    for process in processes:
                        if process.returncode is not None:
                            raise RuntimeError(f"{process.name} exited with {process.returncode}: "
                                               f"{process.log_tail()}")
                        rss = rss_kb(process.popen.pid)
                        rss_samples.setdefault(process.name, []).append((now - start, rss))
                        window.rss_kb[process.name] = rss
                if now - start >= window.start_s + args.window_s:
                    window = Window(now - start)
                    observer.window = window
                    windows.append(window)
            executor.shutdown(1.0)
    finally:
        exits = launcher.stop_nodes(processes)
    return report(args, windows, rss_samples, observer.goals, exits)


def report(args: argparse.Namespace, windows: list[Window], rss_samples: dict[str, list[tuple[float, int]]],
           goals: list[dict], exits: dict) -> dict:
    windows = [w for w in windows if w.latencies_s]
    rows = [{"start_s": round(w.start_s, 1), "steps": w.steps,
             "p50_ms": 1e3 * percentile(w.latencies_s, 0.50), "p99_ms": 1e3 * percentile(w.latencies_s, 0.99),
             "max_ms": 1e3 * max(w.latencies_s), "rss_kb": dict(w.rss_kb)} for w in windows]
    warmup_end_s = windows[0].start_s + args.window_s if windows else 0.0
    memory = {}
    for name, samples in rss_samples.items():
        after = [(t, v) for t, v in samples if t >= warmup_end_s] or samples[-1:]
        baseline = after[0][1]
        memory[name] = {"start_kb": samples[0][1], "warmup_kb": baseline, "end_kb": samples[-1][1],
                        "growth": samples[-1][1] / baseline - 1.0, "span_s": after[-1][0] - after[0][0],
                        "slope_kb_per_min": slope_per_min([t for t, _ in after], [v for _, v in after])}
    failures = [f"{name}: RSS grew {m['growth']:.1%} after warm-up (limit {RSS_GROWTH_LIMIT:.0%})"
                for name, m in memory.items() if m["growth"] > RSS_GROWTH_LIMIT]
    failures += [f"{name}: RSS slope {m['slope_kb_per_min']:.0f} kB/min over {m['span_s']:.0f} s "
                 f"after warm-up (limit {RSS_SLOPE_LIMIT_KB_MIN:g})" for name, m in memory.items()
                 if m["span_s"] >= SLOPE_MIN_SPAN_S and m["slope_kb_per_min"] > RSS_SLOPE_LIMIT_KB_MIN]
    if len(rows) >= 3:
        first, last = rows[1], rows[-1]
        limit_ms = LATENCY_P99_FACTOR * first["p99_ms"] + 1e3 * LATENCY_P99_MARGIN_S
        if last["p99_ms"] > limit_ms:
            failures.append(f"latency p99 {last['p99_ms']:.2f} ms in the last window > {limit_ms:.2f} ms")
    else:
        failures.append(f"only {len(rows)} window(s) with samples: need 3 (warm-up, first, last)")
    return {"minutes": args.minutes, "real_time_factor": args.real_time_factor, "windows": rows,
            "memory": memory, "goals": goals, "node_exits": exits, "failures": failures,
            "verdict": "FAIL" if failures else "PASS"}


def print_report(result: dict) -> None:
    print(f"realtime soak: {result['minutes']:g} min at real-time factor {result['real_time_factor']:g}")
    print(f"{'window s':>9} {'steps':>6} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7}  RSS kB "
          f"({'/'.join(launcher.NODE_NAMES)})")
    for row in result["windows"]:
        rss = "/".join(str(row["rss_kb"].get(name, "-")) for name in launcher.NODE_NAMES)
        print(f"{row['start_s']:>9.0f} {row['steps']:>6} {row['p50_ms']:>7.2f} {row['p99_ms']:>7.2f} "
              f"{row['max_ms']:>7.1f}  {rss}")
    for name, m in result["memory"].items():
        print(f"{name:>16}: RSS start {m['start_kb']} kB, after warm-up {m['warmup_kb']} kB, "
              f"end {m['end_kb']} kB ({m['growth']:+.2%}), slope {m['slope_kb_per_min']:+.1f} kB/min")
    for goal in result["goals"]:
        print(f"  goal -> {goal['target_res_u_ohm']:g} ohm at step {goal['sent_at_step']}: "
              + (f"success={goal['success']} final error {goal['final_error_m']:.2f} m" if "success" in goal
                 else "no result yet" if goal.get("accepted", True) else "rejected"))
    print(f"node exits: {result['node_exits']}")
    for failure in result["failures"]:
        print(f"FAIL: {failure}")
    print(f"verdict: {result['verdict']}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=20.0, help="wall time of the soak (default 20)")
    parser.add_argument("--window-s", type=float, default=60.0, help="latency window (default 60 s)")
    parser.add_argument("--sample-s", type=float, default=5.0, help="RSS sampling interval (default 5 s)")
    parser.add_argument("--real-time-factor", type=float, default=1000.0)
    parser.add_argument("--domain-id", type=int, default=DOMAIN_ID)
    parser.add_argument("--no-maneuvers", dest="maneuvers", action="store_false",
                        help="no /maneuver goals: the scenario's one maneuver, then holding")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args()
    result = run(args)
    print_report(result)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2), encoding="utf-8")
    return 1 if result["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
