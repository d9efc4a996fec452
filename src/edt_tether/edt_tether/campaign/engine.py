"""A campaign's cases in chunks on Dask distributed; every finished chunk kept on disk.

``DIR`` of a campaign:

- ``spec.json``: the canonical SPEC and its digest. A later run into the same ``DIR`` with a
  SPEC whose digest differs is refused (its results would mix with another SPEC's);
- ``chunks/cases-<start>-<stop>.parquet``: one file per finished chunk, written by the
  client (a remote worker need not see ``DIR``) with a rename, so a file is complete or
  absent. A rerun skips the cases these files cover: a killed campaign loses at most the
  chunks in flight;
- ``results.parquet``: every case, in case order, once all are done (:data:`SCHEMA`);
- ``summary.json``: counts, wall time, throughput, workers (:func:`campaign_summary`).

A chunk is one Dask task, :func:`run_chunk`: it rebuilds its cases from the SPEC (a case's
values depend only on its index) and runs them through :mod:`edt_tether.batch`. Every column
but ``wall_time_s`` is therefore the same whatever the workers, the chunk size or the order.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from edt_tether.campaign.spec import CampaignSpec, build_scenario, parse_spec
from edt_tether.model.errors import ParameterError
from edt_tether.settings import setting

#: The keys of ``edt simulate --json`` (docs/cli.md), in the order of the Parquet columns.
SUMMARY_KEYS = ("ok", "converged", "failure", "final_error_m", "y_peak_to_peak_after_maneuver_m",
                "res_total_min_ohm", "res_total_max_ohm", "res_u_commanded_min_ohm",
                "infeasible_command_count", "wall_time_s", "controller", "target_x_m", "target_y_m",
                "final_state", "steps", "authority_lost_count", "hybrid_switch_time_s",
                "current_max_abs_a", "current_limited_count")
#: Columns whose values differ between otherwise identical runs.
NONDETERMINISTIC_COLUMNS = ("wall_time_s",)


def _summary_types() -> dict[str, Any]:
    import pyarrow as pa

    ints = ("infeasible_command_count", "steps", "authority_lost_count", "current_limited_count")
    types = {key: pa.int64() if key in ints else pa.float64() for key in SUMMARY_KEYS}
    types.update(ok=pa.bool_(), converged=pa.bool_(), failure=pa.string(), controller=pa.string(),
                 final_state=pa.list_(pa.float64()))
    return types


def schema(spec: CampaignSpec) -> Any:
    """The Parquet schema: ``case``, the varied keys (dotted names), ``scenario``, the summary."""
    import pyarrow as pa

    kinds = {float: pa.float64(), int: pa.int64(), bool: pa.bool_(), str: pa.string()}
    fields = [pa.field("case", pa.int64(), nullable=False)]
    for key in spec.varied_keys:
        name, _, last = key.rpartition(".")
        definition = setting(name if name and last.isdigit() else key)
        kind = float if definition.kind is list else definition.kind
        fields.append(pa.field(key, kinds[kind]))
    fields.append(pa.field("scenario", pa.string(), nullable=False))
    types = _summary_types()
    fields += [pa.field(key, types[key]) for key in summary_columns(spec)]
    return pa.schema(fields)


def summary_columns(spec: CampaignSpec) -> list[str]:
    """The summary keys that are columns: all but one a varied key already names (``controller``,
    the same value)."""
    return [key for key in SUMMARY_KEYS if key not in spec.varied_keys]


def run_chunk(spec_document: dict[str, Any], start: int, stop: int) -> dict[str, list[Any]]:
    """Cases [start, stop) of the SPEC, as columns (the task each worker runs).

    A case without an equilibrium is a row with ``ok`` false and the reason in ``failure``;
    no case's failure stops the others.
    """
    from edt_tether.batch import simulate_many

    spec = parse_spec(spec_document, check_cases=False)
    cases = list(range(start, stop))
    values = [spec.values(case) for case in cases]
    scenarios = [build_scenario(spec.base, case_values) for case_values in values]
    summaries = simulate_many(scenarios)
    columns: dict[str, list[Any]] = {"case": cases}
    for key in spec.varied_keys:
        columns[key] = [case_values[key] for case_values in values]
    columns["scenario"] = [json.dumps(scenario.to_dict()) for scenario in scenarios]
    for key in summary_columns(spec):
        columns[key] = [summary.get(key) for summary in summaries]
    return columns


def _covered(chunk_dir: Path) -> list[tuple[int, int]]:
    """The case ranges of the chunk files in ``chunk_dir``."""
    ranges = []
    for path in chunk_dir.glob("cases-*-*.parquet"):
        _, start, stop = path.stem.split("-")
        ranges.append((int(start), int(stop)))
    return sorted(ranges)


def pending_ranges(spec: CampaignSpec, covered: Iterable[tuple[int, int]],
                   workers: int = 1) -> list[tuple[int, int]]:
    """Chunks of at most ``chunk_size`` cases over every case no chunk file covers, in case
    order, the last ones smaller (guided self-scheduling).

    A chunk takes ``chunk_size`` cases while more than ``2 * workers`` chunks of that size
    remain; from there each takes ``ceil(remaining / (2 * workers))``, but not fewer than
    ``chunk_size // 8`` (at least 1). With equal chunks to the end, one worker may still run
    its last chunk while the others are idle: up to a chunk's time lost per worker (a
    linear-law case that diverges early ends early, so chunks are not equal). Which cases form a
    chunk changes no result (a case depends only on its index), and a rerun resumes from any
    chunk files.
    """
    gaps = []
    position = 0
    for start, stop in [*sorted(covered), (spec.cases, spec.cases)]:
        if start > position:
            gaps.append((position, min(start, spec.cases)))
        position = max(position, stop)
    remaining = sum(stop - start for start, stop in gaps)
    smallest = max(1, spec.chunk_size // 8)
    ranges = []
    for start, stop in gaps:
        begin = start
        while begin < stop:
            size = min(spec.chunk_size, max(smallest, -(-remaining // (2 * max(1, workers)))), stop - begin)
            if 0 < stop - begin - size < smallest and stop - begin <= spec.chunk_size:
                size = stop - begin
            ranges.append((begin, begin + size))
            begin += size
            remaining -= size
    return ranges


@dataclass
class CampaignRun:
    """What a run of :func:`run_campaign` did."""

    summary: dict[str, Any]
    failed_chunks: list[str] = field(default_factory=list)
    interrupted: bool = False


def prepare_directory(spec: CampaignSpec, out: Path) -> None:
    """Create ``out`` (and ``out/chunks``) or check that it holds this SPEC's results.

    Raises
    ------
    ParameterError
        If ``out`` holds the results of another SPEC, or cannot be written.
    """
    from edt_tether.cli import check_output_dir

    spec_path = out / "spec.json"
    check_output_dir(str(out / "chunks"), "--out")
    if spec_path.exists():
        try:
            recorded = json.loads(spec_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise ParameterError(f"argument --out: {spec_path} is unreadable; remove it or choose "
                                 "another DIR") from None
        if recorded.get("digest") != spec.digest:
            changed = _changed_part(recorded.get("spec", {}), spec.to_dict())
            raise ParameterError(f"argument --out: {out} holds the results of another SPEC ({changed} "
                                 "changed since its first run); choose another DIR or remove it")
    else:
        _write_json(spec_path, {"digest": spec.digest, "spec": spec.to_dict()})


def _changed_part(before: dict[str, Any], after: dict[str, Any]) -> str:
    for part in ("base", "grid", "samples"):
        if before.get(part) != after.get(part):
            old, new = before.get(part) or {}, after.get(part) or {}
            if isinstance(old, dict) and isinstance(new, dict):
                keys = sorted(set(old) ^ set(new))
                keys += sorted(k for k in set(old) & set(new) if old[k] != new[k])
                if keys:
                    return f"{part}.{keys[0]}"
            return part
    return "the SPEC"


def _write_json(path: Path, value: Any) -> None:
    temporary = path.with_suffix(path.suffix + ".tmp")
    temporary.write_text(json.dumps(value, indent=2) + "\n", encoding="utf-8")
    temporary.replace(path)


def _write_chunk(spec: CampaignSpec, out: Path, start: int, stop: int, columns: dict[str, list[Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pydict(columns, schema=schema(spec))
    path = out / "chunks" / f"cases-{start:09d}-{stop:09d}.parquet"
    temporary = path.with_name(path.name + ".tmp")
    pq.write_table(table, temporary)
    temporary.replace(path)


def merge_results(spec: CampaignSpec, out: Path) -> Any:
    """Every chunk file into ``results.parquet`` in case order; returns the table."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(out / "chunks" / f"cases-{start:09d}-{stop:09d}.parquet", schema=schema(spec))
              for start, stop in _covered(out / "chunks")]
    table = pa.concat_tables(tables).sort_by("case")
    if table.num_rows != spec.cases or table.column("case").to_pylist() != list(range(spec.cases)):
        raise RuntimeError(f"the chunk files of {out} do not cover cases 0..{spec.cases - 1} once each")
    temporary = out / "results.parquet.tmp"
    pq.write_table(table, temporary)
    temporary.replace(out / "results.parquet")
    return table


def campaign_summary(table: Any, wall_time_s: float, cases_run: int, workers: int,
                     scheduler: str | None, spec: CampaignSpec, startup_s: float = 0.0) -> dict[str, Any]:
    """``summary.json``: ``cases``, ``ok``, ``converged``, ``failed``, ``wall_time_s``,
    ``trajectories_per_s``, ``workers`` (and what else a reader needs to trust them)."""
    ok = table.column("ok").to_pylist()
    converged = table.column("converged").to_pylist()
    return {
        "cases": table.num_rows,
        "ok": sum(bool(v) for v in ok),
        "converged": sum(bool(v) for v in converged),
        "failed": sum(not v for v in ok),
        "wall_time_s": wall_time_s,
        "trajectories_per_s": cases_run / wall_time_s if wall_time_s > 0.0 else math.inf,
        "workers": workers,
        "scheduler": scheduler or "local",
        "cases_run": cases_run,
        "cases_resumed": table.num_rows - cases_run,
        "startup_s": startup_s,
        "spec_digest": spec.digest,
    }


#: Dask settings of a local cluster (docs/campaign.md, "Cluster overhead"). Dask's defaults
#: sample each worker's stack every 10 ms (the dashboard's profile), tick every event loop
#: every 20 ms, and poll the system and each worker's memory several times a second: on this
#: 2-core machine 2.3-2.7 s of CPU beside 8 s of kernels per 1,000 cases, taken from the
#: cores the kernels run on; with these, 0.8-1.1 s (benchmarks/bench_cluster_overhead.py).
#: No dashboard is started, so nothing reads the profile; a worker's memory is still
#: watched, once a second. A cluster given by ``--scheduler`` keeps its own settings.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def open_client(workers: int | None, scheduler: str | None,
                cluster_config: dict[str, Any] | None = None) -> tuple[Any, int]:
    """A Dask client on ``scheduler`` or on a new local cluster of ``workers`` processes
    (one thread each: the kernel is single-threaded) with the Dask settings ``cluster_config``
    (default :data:`LOCAL_CLUSTER_CONFIG`); returns it and the worker count.

    Raises
    ------
    ParameterError
        If the scheduler cannot be reached or has no worker.
    """
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as error:
            raise ParameterError(f"argument --scheduler: cannot reach {scheduler}: {error}") from None
        try:
            client.wait_for_workers(1, timeout=30)
        except TimeoutError:
            client.close()
            raise ParameterError(f"argument --scheduler: {scheduler} has no worker after 30 s") from None
        return client, len(client.scheduler_info(n_workers=-1)["workers"])
    import dask

    with dask.config.set(LOCAL_CLUSTER_CONFIG if cluster_config is None else cluster_config):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), int(workers)


def warm_worker(gains: bool = True) -> float:
    """Load what every case needs (numba's compiled kernels; python-control if ``gains``: the
    linear law's pole placement), so that the first chunk of a worker costs what the others
    cost; returns the seconds it took."""
    started = time.perf_counter()
    if gains:
        import control  # noqa: F401

    from edt_tether.batch import warm_compiled

    warm_compiled()
    return time.perf_counter() - started


def needs_gains(spec: CampaignSpec) -> bool:
    """Whether some case may run a law with a placed gain (linear or hybrid)."""
    laws = {spec.base.get("controller", "fl")}
    laws |= {value for key, values in spec.grid if key == "controller" for value in values}
    laws |= {value for draw in spec.draws if draw.key == "controller" for value in draw.arguments}
    return bool(laws - {"fl"})


def warm_up(client: Any, spec: CampaignSpec | None = None) -> float:
    """:func:`warm_worker` on every worker of the cluster; the longest time (s)."""
    gains = spec is None or needs_gains(spec)
    return max(client.run(warm_worker, gains).values(), default=0.0)


def close_client(client: Any) -> None:
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def run_campaign(spec: CampaignSpec, out: Path, client: Any, workers: int, scheduler: str | None,
                 progress: Callable[[int, int, float], None] | None = None,
                 startup_s: float = 0.0) -> CampaignRun:
    """Run every case no chunk file of ``out`` holds, then merge and summarise.

    ``progress(done, total, elapsed_s)`` is called after each chunk; ``startup_s`` (the
    cluster's start and warm-up) goes into the summary. A chunk whose task fails
    (an exception on the worker, a worker lost for good) is reported and not written; the
    others are kept, and a rerun retries it. Ctrl-C cancels what is in flight and keeps
    what has finished.
    """
    from distributed import as_completed

    prepare_directory(spec, out)
    pending = pending_ranges(spec, _covered(out / "chunks"), workers)
    total = spec.cases
    done = total - sum(stop - start for start, stop in pending)
    started = time.perf_counter()
    document = spec.to_dict()
    futures = {client.submit(run_chunk, document, start, stop, pure=False): (start, stop)
               for start, stop in pending}
    failed: list[str] = []
    cases_run = 0
    interrupted = False
    if progress is not None:
        progress(done, total, 0.0)
    try:
        for future in as_completed(futures):
            start, stop = futures[future]
            try:
                columns = future.result()
            except Exception as error:  # noqa: BLE001 - a failed chunk must not lose the others
                failed.append(f"cases {start}-{stop - 1}: {type(error).__name__}: {error}")
                continue
            _write_chunk(spec, out, start, stop, columns)
            done += stop - start
            cases_run += stop - start
            if progress is not None:
                progress(done, total, time.perf_counter() - started)
    except KeyboardInterrupt:
        interrupted = True
        client.cancel(list(futures))
    wall = time.perf_counter() - started
    if failed or interrupted:
        return CampaignRun({"cases": total, "cases_done": done, "cases_run": cases_run, "wall_time_s": wall,
                            "workers": workers}, failed, interrupted)
    table = merge_results(spec, out)
    summary = campaign_summary(table, wall, cases_run, workers, scheduler, spec, startup_s)
    _write_json(out / "summary.json", summary)
    return CampaignRun(summary)
