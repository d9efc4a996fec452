"""Process wall time of the commands a user types most, against the interpreter's own floor.

`edt equilibria --res-u 10` (target <= 0.3 s) and `edt simulate` of Fig. 8 (target <= 1.0 s),
each the median of 5 runs, printed beside `python -c pass` and `python -c "import numpy"` run
the same way in this invocation: what a command costs above the floor is what the project
controls (on this machine the floor alone is 0.2-0.35 s, and varies with the load).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

RUNS = 5
BIN = Path(sys.executable).parent
TARGETS = {"edt equilibria --res-u 10": 0.3, "edt simulate (Fig. 8)": 1.0}


def wall(command: list[str]) -> float:
    """Median wall time (s) of ``command`` over :data:`RUNS` runs."""
    times = []
    for _ in range(RUNS):
        started = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def main() -> int:
    python = str(BIN / "python")
    floor = {"python -c pass": wall([python, "-c", "pass"]),
             "python -c 'import numpy'": wall([python, "-c", "import numpy"])}
    measured = {"edt equilibria --res-u 10": wall([str(BIN / "edt"), "equilibria", "--res-u", "10"]),
                "edt simulate (Fig. 8)": wall([str(BIN / "edt"), "simulate"])}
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
