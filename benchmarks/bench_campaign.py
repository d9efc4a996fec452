"""Campaign engine: 10^4 Fig.-8-length closed loops on this machine, against simulate().

The cases (60,000 s, 10 s control period, 6,001 steps each):

- 5,000 linear-law recoveries of the 10 ohm equilibrium (quadrant 3, the paper's poles) from
  offsets drawn normal(0, 150 m) in x and y;
- 5,000 feedback-linearization maneuvers of Fig. 8 (10 -> 50 ohm) with the subsatellite mass
  drawn uniform(27, 33 kg): every case solves its own start and target equilibria.

Printed, all measured in this invocation (the numba cache is warmed first, and reported):

1. the wall time of the 10^4 cases on a local cluster of 2 workers (target <= 60 s);
2. per-core throughput against simulate() on the first 10 cases of both SPECs, run here one
   after the other, after one untimed run of each law (python-control's import and first
   pole placement, 2 s once per process, are not a case's cost) (target >= 50x). The 20
   cases run right before and again right after the 10^4 cases, and the ratio takes the
   mean of both: the host's speed drifts by 10-15 % within a minute here (the same 2,000
   cases on 2 workers: 383-443 cases/s in three runs), and one baseline measured at one
   moment moved the ratio by as much;
3. the throughput of 2 workers against 1 worker on the same 2,000 cases (target >= 1.7x):
   ``--repeats`` pairs (default 3) of a 1-worker and a 2-worker campaign, each on a new local
   cluster, run back to back; the target takes the median of the pairs' ratios (one pair
   alone moved between 1.50x and 1.78x from run to run: another process on either core
   during one of the two runs of a pair decides it);
4. beside 3, no target: the ceiling of this machine, the same cases' kernel in one process
   against two processes at once, without Dask. Both cores busy run slower than one (shared
   caches, the host's clock): 3 cannot exceed this ratio, and 4 minus 3 is what Dask and
   the campaign's client cost.

A machine whose second core is busy with something else misses 1 and 3: run it on a quiet one.

Run: .venv/bin/python benchmarks/bench_campaign.py [--repeats N]

Exit status 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import multiprocessing
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from edt_tether.batch import warm_compiled
from edt_tether.campaign.engine import close_client, open_client, run_campaign, warm_up
from edt_tether.campaign.spec import parse_spec
from edt_tether.simulation import simulate

CASES_PER_SPEC = 5000
BASELINE_CASES = 20
SCALING_CASES = 2000
#: Smaller chunks for the scaling run, so that both workers stay busy to the end.
SCALING_CHUNK = 100
TARGET_WALL_S = 60.0
TARGET_PER_CORE_RATIO = 50.0
TARGET_SCALING = 1.7


def linear_spec(count: int, chunk_size: int = 250) -> dict:
    return {"base": {"controller": "linear", "from_res_u_ohm": 10.0, "to_res_u_ohm": 10.0, "quadrant": 3,
                     "duration_s": 60000.0},
            "samples": {"count": count, "seed": 1,
                        "vary": {"initial_offset_m.0": {"normal": [0.0, 150.0]},
                                 "initial_offset_m.1": {"normal": [0.0, 150.0]}}},
            "chunk_size": chunk_size}


def fl_spec(count: int, chunk_size: int = 250) -> dict:
    return {"base": {"controller": "fl", "from_res_u_ohm": 10.0, "to_res_u_ohm": 50.0, "quadrant": 3,
                     "maneuver_time_s": 30000.0, "duration_s": 60000.0},
            "samples": {"count": count, "seed": 2,
                        "vary": {"tether.subsatellite_mass_kg": {"uniform": [27.0, 33.0]}}},
            "chunk_size": chunk_size}


def run(specs: list[dict], workers: int, root: Path) -> tuple[float, int, float]:
    """(wall time of the cases, cases, startup) of the SPECs on a new local cluster."""
    started = time.perf_counter()
    client, count = open_client(workers, None)
    try:
        warm_up(client)
        startup_s = time.perf_counter() - started
        wall, cases = 0.0, 0
        for index, document in enumerate(specs):
            spec = parse_spec(document, check_cases=False)
            out = root / f"w{workers}-{index}"
            shutil.rmtree(out, ignore_errors=True)
            result = run_campaign(spec, out, client, count, None)
            assert not result.failed_chunks, result.failed_chunks
            wall += result.summary["wall_time_s"]
            cases += result.summary["cases_run"]
    finally:
        close_client(client)
    return wall, cases, startup_s


def _kernel_process(documents: list[dict], start: multiprocessing.synchronize.Barrier,
                    elapsed: multiprocessing.queues.Queue) -> None:
    """Run the chunks of ``documents`` after every process reached ``start``; report the time."""
    from edt_tether.campaign.engine import run_chunk

    start.wait()
    started = time.perf_counter()
    for document in documents:
        run_chunk(document, 0, document["samples"]["count"])
    elapsed.put(time.perf_counter() - started)


def kernel_throughput(documents: list[dict], processes: int) -> float:
    """Cases per second of ``processes`` forked processes each running every case of
    ``documents`` at once (the kernels are compiled in this process before the fork)."""
    context = multiprocessing.get_context("fork")
    start, elapsed = context.Barrier(processes + 1), context.Queue()
    children = [context.Process(target=_kernel_process, args=(documents, start, elapsed))
                for _ in range(processes)]
    for child in children:
        child.start()
    start.wait()
    times = [elapsed.get() for _ in children]
    for child in children:
        child.join()
    cases = sum(document["samples"]["count"] for document in documents)
    return processes * cases / max(times)


def parse_repeats(description: str, default: int, what: str) -> int:
    """``--repeats N`` of a benchmark's command line (N >= 1, else exit 2 naming it)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--repeats", type=int, default=default, help=f"{what} (default {default})")
    repeats = parser.parse_args().repeats
    if repeats < 1:
        parser.error(f"argument --repeats: {repeats} must be >= 1")
    return repeats


def main() -> int:
    repeats = parse_repeats(__doc__.splitlines()[0], 3, "pairs of 1- and 2-worker runs")
    started = time.perf_counter()
    warm_compiled()  # compile (or load) both entry points and load the machine code before timing
    from edt_tether.batch import prepare
    from edt_tether.batch import run as run_batch

    print(f"numba kernels compiled or loaded in {time.perf_counter() - started:.1f} s (not timed below)")

    baseline_scenarios = []
    for document in (linear_spec(BASELINE_CASES // 2), fl_spec(BASELINE_CASES // 2)):
        spec = parse_spec(document, check_cases=False)
        baseline_scenarios += [spec.scenario(i) for i in range(spec.cases)]
    for scenario in (baseline_scenarios[0], baseline_scenarios[-1]):
        simulate(scenario)  # once per law untimed: python-control's import and first gain (2 s)

    def simulate_per_case() -> float:
        t0 = time.perf_counter()
        for scenario in baseline_scenarios:
            simulate(scenario)
        return (time.perf_counter() - t0) / len(baseline_scenarios)

    simulate_before_s = simulate_per_case()
    t0 = time.perf_counter()
    run_batch([prepare(s) for s in baseline_scenarios] * 20)
    batch_per_case_s = (time.perf_counter() - t0) / (20 * len(baseline_scenarios))

    half = SCALING_CASES // 2
    scaling_specs = [linear_spec(half, SCALING_CHUNK), fl_spec(half, SCALING_CHUNK)]
    ceiling = kernel_throughput(scaling_specs, 2) / kernel_throughput(scaling_specs, 1)
    with tempfile.TemporaryDirectory(prefix="bench_campaign_") as tmp:
        root = Path(tmp)
        wall, cases, startup = run([linear_spec(CASES_PER_SPEC), fl_spec(CASES_PER_SPEC)], 2, root)
        simulate_after_s = simulate_per_case()
        per_core = cases / wall / 2.0
        pairs = []
        for _ in range(repeats):
            wall_1, cases_1, _ = run(scaling_specs, 1, root)
            wall_2, cases_2, _ = run(scaling_specs, 2, root)
            pairs.append((cases_1 / wall_1, cases_2 / wall_2))
    simulate_per_case_s = 0.5 * (simulate_before_s + simulate_after_s)
    ratio = per_core * simulate_per_case_s
    ratios = [two / one for one, two in pairs]
    scaling = statistics.median(ratios)
    rate_1 = statistics.median(one for one, _ in pairs)
    rate_2 = statistics.median(two for _, two in pairs)
    print(f"simulate(): {simulate_per_case_s * 1e3:.0f} ms per case (mean of {len(baseline_scenarios)} cases "
          f"before the 10^4 cases, {simulate_before_s * 1e3:.0f} ms, and after, "
          f"{simulate_after_s * 1e3:.0f} ms); "
          f"batch kernel in this process: {batch_per_case_s * 1e3:.2f} ms per case")
    checks = [
        (f"1. {cases} cases on 2 workers: {wall:.1f} s wall ({cases / wall:.0f} cases/s; cluster start and "
         f"warm-up {startup:.1f} s more)", wall <= TARGET_WALL_S, f"<= {TARGET_WALL_S:g} s"),
        (f"2. per-core throughput {per_core:.1f} cases/s = {ratio:.0f}x simulate() "
         f"({1.0 / simulate_per_case_s:.2f} cases/s)", ratio >= TARGET_PER_CORE_RATIO,
         f">= {TARGET_PER_CORE_RATIO:g}x"),
        (f"3. 2 workers {rate_2:.0f} cases/s vs 1 worker {rate_1:.0f} cases/s (medians): median ratio "
         f"{scaling:.2f}x of {len(pairs)} pairs ({', '.join(f'{r:.2f}' for r in ratios)})",
         scaling >= TARGET_SCALING, f">= {TARGET_SCALING:g}x"),
    ]
    failed = 0
    for text, ok, target in checks:
        print(f"{'PASS' if ok else 'FAIL'}  {text}  (target {target})")
        failed += not ok
    print(f"      4. this machine's ceiling for 3, two processes of the kernel at once against one, "
          f"no Dask: {ceiling:.2f}x")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
