"""`edt launch` refuses what a node would refuse before any process starts, and keeps what a
broken run collected (issue 14, launcher parts).

Table-driven: each bad input (scenario file ``launch:`` parameters, faults, flags) must exit 2
with one line on stderr naming the key, no traceback, and no node started (no node log in the
log directory). A stalled loop (the plant stopped with SIGSTOP) is reported within a few
seconds of wall time, naming the node and the sim time, with the partial summary written.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from edt_tether.tools.launcher import EXIT_TIMEOUT, EXIT_USAGE, STALL_S
from system_harness import NodeProcess, RosTestBed, wait_until

EDT = str(Path(sys.executable).with_name("edt"))
SHORT = {"maneuver_time_s": 2000.0, "duration_s": 3000.0}

BAD = [
    ({"launch": {"parameters": {"plant_node": {"lockstep_timeout_s": -1.0}}}}, [],
     ["launch.parameters.plant_node", "lockstep_timeout_s"]),
    ({"launch": {"parameters": {"plant_node": {"no_such_parameter": 1}}}}, [],
     ["launch.parameters.plant_node.no_such_parameter", "has no parameter"]),
    ({"launch": {"parameters": {"controller_node": {"max_step_jump": "ten"}}}}, [],
     ["launch.parameters.controller_node", "max_step_jump"]),
    ({"launch": {"parameters": {"actuator_node": {"potentiometer.min_ohm": 2000.0}}}}, [],
     ["launch.parameters.actuator_node", "min_ohm"]),
    ({"launch": {"faults": [{"kill": "controller_node", "at_s": 5000.0}]}}, [],
     ["kill controller_node", "at_s = 5000 s is after the run's end", "duration_s = 3000 s"]),
    ({}, ["--kill", "actuator_node@99999"], ["kill actuator_node", "after the run's end"]),
    ({}, ["--namespace", "1tether"], ["--namespace", "not a valid ROS namespace"]),
    ({}, ["--real-time-factor", "0"], ["--real-time-factor"]),
    # output paths are checked before anything starts, as edt simulate's
    ({}, ["--summary", "/nonexistent-edt-dir/summary.json"],
     ["argument --summary: cannot write /nonexistent-edt-dir/summary.json: no directory"]),
    ({}, ["--csv", "."], ["argument --csv: cannot write .: it is a directory"]),
    ({}, ["--record", "/nonexistent-edt-dir/run.mcap"], ["argument --record: cannot write"]),
    ({}, ["--plot", "/nonexistent-edt-dir/run.png"], ["argument --plot: cannot write"]),
]


@pytest.mark.parametrize(("extra_keys", "flags", "words"), BAD, ids=[words[0] for *_, words in BAD])
def test_bad_input_is_refused_before_anything_starts(ros: RosTestBed, extra_keys: dict, flags: list,
                                                     words: list) -> None:
    scenario = ros.tmp_path / "scenario.yaml"
    scenario.write_text(yaml.safe_dump({**SHORT, **extra_keys}), encoding="utf-8")
    log_dir = ros.tmp_path / "logs"
    done = subprocess.run([EDT, "launch", str(scenario), "--log-dir", str(log_dir), *flags], env=ros.env,
                          capture_output=True, text=True, timeout=60)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == EXIT_USAGE, done.stderr
    assert len(lines) == 1 and "Traceback" not in done.stderr, lines
    for text in words:
        assert text in lines[0], (text, lines[0])
    assert not list(log_dir.glob("*.log")) if log_dir.exists() else True  # no node was started


def test_a_stopped_plant_is_reported_within_seconds_with_the_partial_results(ros: RosTestBed) -> None:
    scenario = ros.tmp_path / "scenario.yaml"
    scenario.write_text(yaml.safe_dump({"maneuver_time_s": 30000.0, "duration_s": 60000.0}), encoding="utf-8")
    summary_path, csv_path = ros.tmp_path / "summary.json", ros.tmp_path / "run.csv"
    stderr_path = ros.tmp_path / "launch.stderr"
    with open(stderr_path, "wb") as stderr, open(ros.tmp_path / "launch.stdout", "wb") as stdout:
        launcher = subprocess.Popen([EDT, "launch", str(scenario), "--mode", "realtime", "--real-time-factor",
                                     "2000", "--summary", str(summary_path), "--csv", str(csv_path)],
                                    env=ros.env, stdout=stdout, stderr=stderr, start_new_session=True)
    ros.processes.started.append(NodeProcess("launcher", launcher, ros.tmp_path / "launch.stdout",
                                             stderr_path))
    wait_until(lambda: "every loop topic matched" in stderr_path.read_text(encoding="utf-8"), 120.0,
               "the launcher's nodes to be active", ros.processes)
    time.sleep(2.0)  # 2 s at 2000x: t = 4000 s
    text = stderr_path.read_text(encoding="utf-8")
    plant_pid = int(text.split("plant_node (pid ")[1].split(")")[0])
    os.kill(plant_pid, signal.SIGSTOP)
    stopped_at = time.monotonic()
    assert launcher.wait(timeout=60.0) == EXIT_TIMEOUT
    reported_after_s = time.monotonic() - stopped_at
    assert reported_after_s <= STALL_S + 3.0
    text = stderr_path.read_text(encoding="utf-8")
    assert f"plant_node (pid {plant_pid}) is stopped" in text and "the loop stalled at sim time t = " in text
    assert "Traceback" not in text
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    assert summary["partial"] is True and "stalled" in summary["partial_reason"]
    assert 100 < summary["steps"] < 6001
    assert len(csv_path.read_text(encoding="utf-8").splitlines()) == summary["steps"] + 1
