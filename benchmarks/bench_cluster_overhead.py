"""CPU that a local Dask cluster spends beside the kernels: the campaign's settings against Dask's defaults.

The same campaign (500 linear-law recoveries and 500 Fig.-8 maneuvers, chunks of 50, the
cases of ``bench_campaign.py``) runs on a local cluster of 2 workers opened by
:func:`edt_tether.campaign.engine.open_client` (its ``LOCAL_CLUSTER_CONFIG``) and on one opened
the same way with Dask's default settings, alternately, ``--repeats`` times each. Printed per
run: wall time and the CPU seconds of every process of the cluster (the client with the
scheduler and the nannies, and the workers), and of the workers' task threads
(the kernels) apart. Everything else is overhead: heartbeats, event-loop ticks, system and
memory monitors, the stack profiler, and the client writing the chunk files.

CPU time is what this compares (it is the same work on a busy machine); the medians' ratio
of the overheads is printed. No target: it explains the 2-worker scaling of bench_campaign.py,
since on 2 cores each second of overhead is taken from a kernel.

Run: .venv/bin/python benchmarks/bench_cluster_overhead.py [--repeats N]
"""

from __future__ import annotations

import contextlib
import os
import resource
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from bench_campaign import fl_spec, linear_spec, parse_repeats
from edt_tether.campaign import engine
from edt_tether.campaign.spec import parse_spec

CASES_PER_SPEC = 500
CHUNK = 50


def process_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def thread_cpu_s() -> dict[int, float]:
    """CPU seconds of each thread of this process, by native thread id (/proc)."""
    ticks = os.sysconf("SC_CLK_TCK")
    times = {}
    for tid in os.listdir("/proc/self/task"):
        with contextlib.suppress(OSError):
            with open(f"/proc/self/task/{tid}/stat", encoding="ascii") as handle:
                fields = handle.read().rsplit(")", 1)[1].split()
            times[int(tid)] = (int(fields[11]) + int(fields[12])) / ticks
    return times


def worker_cpu() -> tuple[float, dict[int, float], list[int]]:
    """(process CPU, threads' CPU, ids of the worker's task threads) on a worker."""
    executor_threads = [thread.native_id for thread in threading.enumerate()
                        if "Dask-Default-Threads" in thread.name]
    return process_cpu_s(), thread_cpu_s(), executor_threads


def one_run(settings: dict | None, root: Path) -> tuple[float, float, float]:
    """(wall s, cluster CPU s, task threads' CPU s) of the campaign on a new cluster."""
    client, workers = engine.open_client(2, None, settings)
    try:
        engine.warm_up(client)
        client_0, workers_0 = process_cpu_s(), client.run(worker_cpu)
        started = time.perf_counter()
        documents = (linear_spec(CASES_PER_SPEC, CHUNK), fl_spec(CASES_PER_SPEC, CHUNK))
        for index, document in enumerate(documents):
            out = root / str(index)
            shutil.rmtree(out, ignore_errors=True)
            engine.run_campaign(parse_spec(document, check_cases=False), out, client, workers, None)
        wall = time.perf_counter() - started
        client_1, workers_1 = process_cpu_s(), client.run(worker_cpu)
    finally:
        engine.close_client(client)
    total = client_1 - client_0
    tasks = 0.0
    for address, (cpu_1, threads_1, executors) in workers_1.items():
        cpu_0, threads_0, _ = workers_0[address]
        total += cpu_1 - cpu_0
        tasks += sum(threads_1.get(tid, 0.0) - threads_0.get(tid, 0.0) for tid in executors)
    return wall, total, tasks


def main() -> int:
    repeats = parse_repeats(__doc__.splitlines()[0], 2, "runs of each kind")
    kinds = {"Dask defaults": {}, "campaign settings": None}
    overheads: dict[str, list[float]] = {kind: [] for kind in kinds}
    with tempfile.TemporaryDirectory(prefix="bench_overhead_") as tmp:
        for _ in range(repeats):
            for kind, settings in kinds.items():
                wall, total, tasks = one_run(settings, Path(tmp))
                overheads[kind].append(total - tasks)
                print(f"{kind:18s} wall {wall:5.1f} s  cluster CPU {total:5.2f} s  kernels {tasks:5.2f} s  "
                      f"overhead {total - tasks:4.2f} s", flush=True)
    before, after = (statistics.median(overheads[kind]) for kind in kinds)
    print(f"overhead per {2 * CASES_PER_SPEC} cases (medians): {before:.2f} s with Dask's defaults, "
          f"{after:.2f} s with the campaign's settings ({before / after:.1f}x less)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
