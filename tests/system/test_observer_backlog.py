"""The launcher's observer gets every sample of a run whose launcher got no CPU (issue 12).

The extreme of an oversubscribed machine: ``edt launch`` is stopped (SIGSTOP) from the moment
it activates the loop until the plant has finished, so the three nodes run the whole loop
while nobody takes the observer's samples. Its participant's shared-memory port keeps the first
512 messages (~170 steps), drops the rest, and the writers resend them after their next
heartbeat (tools/observer.py). The old end of run (0.1 s without a message) took the silence
before that resend for the end: the last steps were missing, in most runs. The launcher must
wait for the newest sample each node reports writing and give the offline trajectory.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import yaml
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from system_harness import START_TIMEOUT_S, wait_until

#: 301 lockstep steps: 903 loop samples, more than the port holds and fewer than a loop
#: writer's history (1000), so that every dropped one can still be resent.
SHORT = {"maneuver_time_s": 2000.0, "duration_s": 3000.0}


def test_a_launcher_stopped_while_the_loop_runs_still_gets_every_step(ros) -> None:
    scenario_path = ros.tmp_path / "short.yaml"
    scenario_path.write_text(yaml.safe_dump(SHORT), encoding="utf-8")
    summary_path = ros.tmp_path / "summary.json"
    diagnostics = ros.probe().watch_diagnostics()  # /diagnostics only: no loop reader
    launch = ros.processes.start("edt_launch", [
        sys.executable, "-m", "edt_tether.cli", "launch", str(scenario_path), "--summary", str(summary_path),
        "--timeout", "180", "--log-dir", str(ros.tmp_path / "launch")])
    wait_until(lambda: "activated" in launch.stderr(), 3 * START_TIMEOUT_S, "the launcher's activation",
               ros.processes)
    os.kill(launch.popen.pid, signal.SIGSTOP)
    try:
        wait_until(lambda: diagnostics.get("plant_node", {}).get("phase") == "finished", START_TIMEOUT_S,
                   "the end of the run (the launcher stopped)")
        time.sleep(0.5)
    finally:
        os.kill(launch.popen.pid, signal.SIGCONT)
    try:
        code = launch.popen.wait(120.0)
    except subprocess.TimeoutExpired:
        code = None
    assert code == 0, launch.stderr()
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    offline = simulate(Scenario(**SHORT)).summary()
    assert (summary["steps"], summary["missing_steps"]) == (301, 0), launch.stderr()
    assert summary["final_error_m"] == offline["final_error_m"]
    assert "warning" not in launch.stderr(), launch.stderr()
