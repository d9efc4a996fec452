"""`edt launch` as a user runs it: the live status line on a terminal only, and a node that dies.

The launcher is started as a process (its own session, the test's tag and domain) and added to
the test bed, so that it and its three nodes are ended even when an assertion fails.
"""

from __future__ import annotations

import os
import pty
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from edt_tether.tools.launcher import EXIT_NODE_DIED
from system_harness import NodeProcess, RosTestBed, wait_until

EDT = str(Path(sys.executable).with_name("edt"))
#: A 20,000 s fl maneuver: 2,001 lockstep steps, a few seconds over DDS.
SHORT_SCENARIO = {"controller": "fl", "from_res_u_ohm": 10.0, "to_res_u_ohm": 50.0, "quadrant": 3,
                  "maneuver_time_s": 10000.0, "duration_s": 20000.0}
STATUS_PATTERN = re.compile(
    r"\rt = +(\d+) s +x +\d+ real time +distance to target +([0-9.]+) m +Res +([0-9.]+) ohm")


def _scenario_file(ros: RosTestBed, values: dict) -> Path:
    path = ros.tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(values), encoding="utf-8")
    return path


def _start_launcher(ros: RosTestBed, name: str, argv: list[str], stderr) -> subprocess.Popen:
    out_path = ros.tmp_path / f"{name}.stdout"
    with open(out_path, "wb") as out:
        popen = subprocess.Popen([EDT, "launch", *argv], env=ros.env, stdout=out, stderr=stderr,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
    ros.processes.started.append(NodeProcess(name, popen, out_path, ros.tmp_path / f"{name}.stderr"))
    return popen


def _read_pty(master_fd: int, popen: subprocess.Popen, timeout_s: float) -> str:
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            data = os.read(master_fd, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    popen.wait(timeout=max(1.0, deadline - time.monotonic()))
    return b"".join(chunks).decode("utf-8", errors="replace")


def test_live_status_line_on_a_terminal_and_not_in_a_log(ros: RosTestBed) -> None:
    scenario = _scenario_file(ros, SHORT_SCENARIO)
    master_fd, slave_fd = pty.openpty()
    try:
        on_terminal = _start_launcher(ros, "launch_tty", [str(scenario)], slave_fd)
        os.close(slave_fd)
        terminal_text = _read_pty(master_fd, on_terminal, timeout_s=240.0)
    finally:
        os.close(master_fd)
    assert on_terminal.returncode == 0, terminal_text
    lines = STATUS_PATTERN.findall(terminal_text)
    assert lines, terminal_text
    sim_times = [int(t) for t, _, _ in lines]
    assert sim_times == sorted(sim_times) and sim_times[-1] <= 20000
    # every Res shown lies in the range the same maneuver applies offline (2 decimals shown)
    offline = simulate(Scenario.from_dict(SHORT_SCENARIO)).summary()
    assert all(offline["res_total_min_ohm"] - 0.01 <= float(res) <= offline["res_total_max_ohm"] + 0.01
               for _, _, res in lines), (lines, offline["res_total_min_ohm"], offline["res_total_max_ohm"])

    log_path = ros.tmp_path / "launch_log.stderr"
    with open(log_path, "wb") as log:
        in_log = _start_launcher(ros, "launch_log", [str(scenario)], log)
    in_log.wait(timeout=240.0)
    log_text = log_path.read_text(encoding="utf-8")
    assert in_log.returncode == 0, log_text
    assert "distance to target" not in log_text and "\r" not in log_text
    assert "every loop topic matched" in log_text


def test_a_node_killed_mid_run_stops_the_run_and_is_named(ros: RosTestBed) -> None:
    # realtime at 100x: the 60,000 s Fig. 8 run would take 10 minutes, time enough to kill a node
    scenario = _scenario_file(ros, {**SHORT_SCENARIO, "maneuver_time_s": 30000.0, "duration_s": 60000.0})
    log_path = ros.tmp_path / "launch_kill.stderr"
    with open(log_path, "wb") as log:
        launcher = _start_launcher(ros, "launch_kill", [str(scenario), "--mode", "realtime",
                                                        "--real-time-factor", "100"], log)

    def controller_pid() -> int | None:
        found = re.search(r"controller_node \(pid (\d+)\)", log_path.read_text(encoding="utf-8"))
        return int(found.group(1)) if found else None

    wait_until(lambda: "every loop topic matched" in log_path.read_text(encoding="utf-8"), 120.0,
               "the launcher's nodes to match")
    pid = controller_pid()
    assert pid is not None
    os.kill(pid, signal.SIGKILL)
    launcher.wait(timeout=60.0)
    text = log_path.read_text(encoding="utf-8")
    assert launcher.returncode == EXIT_NODE_DIED, text
    assert "controller_node exited early with signal 9" in text
    # the launcher stopped the other two nodes before it exited
    for other in re.findall(r"(?:plant|actuator)_node \(pid (\d+)\)", text):
        wait_until(lambda other=other: not Path(f"/proc/{other}").exists()
                   or "zombie" in Path(f"/proc/{other}/status").read_text(), 10.0, f"pid {other} to end")
