"""Process wall time of the commands a user types most, against the interpreter's own floor.

`edt equilibria --res-u 10` (target <= 0.3 s) and `edt simulate` of Fig. 8 (target <= 1.0 s),
each the median of 5 runs, printed beside `python -c pass` and `python -c "import numpy"` run
the same way in this invocation: what a command costs above the floor is what the project
controls (on this machine the floor alone is 0.2-0.35 s, and varies with the load).

`edt launch` (issue 12, target <= 2 s): ``startup_s`` of ``edt launch --json`` (process start of
the three nodes to the first control step: imports, configure, discovery, the lifecycle
bring-up, the plant's start delay and the first join gate), median of 5 runs of a 301-step
scenario, beside the floor of one node process (``python -c "import rclpy"``).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RUNS = 5
BIN = Path(sys.executable).parent
TARGETS = {"edt equilibria --res-u 10": 0.3, "edt simulate (Fig. 8)": 1.0, "edt launch startup_s": 2.0}
#: A 301-step run: the start-up is what is timed, not the loop.
LAUNCH_SCENARIO = "duration_s: 3000.0\nmaneuver_time_s: 2000.0\n"


def wall(command: list[str]) -> float:
    """Median wall time (s) of ``command`` over :data:`RUNS` runs."""
    times = []
    for _ in range(RUNS):
        started = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def launch_startup_s() -> float:
    """Median ``startup_s`` of ``edt launch --json`` over :data:`RUNS` runs (own domain id)."""
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("EDT_BENCH_DOMAIN_ID", "93"),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with tempfile.TemporaryDirectory(prefix="edt_bench_startup_") as directory:
        scenario = Path(directory) / "short.yaml"
        scenario.write_text(LAUNCH_SCENARIO, encoding="utf-8")
        env["ROS_LOG_DIR"] = directory
        values = []
        for _ in range(RUNS):
            done = subprocess.run([str(BIN / "edt"), "launch", str(scenario), "--json"], check=True,
                                  capture_output=True, text=True, env=env, timeout=120)
            values.append(json.loads(done.stdout)["startup_s"])
    return statistics.median(values)


def main() -> int:
    python = str(BIN / "python")
    floor = {"python -c pass": wall([python, "-c", "pass"]),
             "python -c 'import numpy'": wall([python, "-c", "import numpy"]),
             "python -c 'import rclpy'": wall([python, "-c", "import rclpy"])}
    measured = {"edt equilibria --res-u 10": wall([str(BIN / "edt"), "equilibria", "--res-u", "10"]),
                "edt simulate (Fig. 8)": wall([str(BIN / "edt"), "simulate"]),
                "edt launch startup_s": launch_startup_s()}
    for name, seconds in floor.items():
        print(f"      {name:28s} {seconds:6.3f} s  (floor)")
    failed = 0
    numpy_floor = floor["python -c 'import numpy'"]
    for name, seconds in measured.items():
        ok = seconds <= TARGETS[name]
        failed += not ok
        print(f"{'PASS' if ok else 'FAIL'}  {name:28s} {seconds:6.3f} s  target <= {TARGETS[name]:g} s; "
              f"{seconds - numpy_floor:+.3f} s over the numpy floor ({seconds / numpy_floor:.2f}x)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
