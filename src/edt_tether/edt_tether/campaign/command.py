"""``edt campaign SPEC.yaml --out DIR``: a campaign on Dask distributed (docs/campaign.md).

Exit statuses: 0 every case ran (whatever their outcomes), 1 a chunk failed or the results
could not be written (finished chunks are kept; a rerun resumes), 2 a bad SPEC or argument,
130 interrupted (finished chunks are kept).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

from edt_tether.model.errors import ParameterError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def build_parser() -> argparse.ArgumentParser:
    from edt_tether.cli import _Parser

    parser = _Parser(prog="edt campaign", description="Run the cases of a campaign SPEC (a base "
                     "scenario, a grid, Monte Carlo samples) on Dask distributed; results to Parquet.")
    parser.add_argument("spec", metavar="SPEC.yaml", help="the campaign (docs/campaign.md)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="results.parquet, summary.json, plots, and the chunks a rerun resumes from")
    parser.add_argument("--workers", type=_workers, default=None, metavar="N",
                        help="local cluster of N worker processes (default: the cores, "
                        f"{os.cpu_count()} here)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on an existing cluster (tcp://HOST:PORT of `dask scheduler`)")
    parser.add_argument("--json", action="store_true", help="print summary.json")
    parser.add_argument("--no-progress", action="store_true", help="no progress line on a terminal")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    return parser


def _workers(text: str) -> int:
    from edt_tether.cli import bounded_integer

    return bounded_integer("workers", 1, 1024)(text)


def load_spec(path: str):
    """The checked :class:`~edt_tether.campaign.spec.CampaignSpec` of a SPEC file."""
    from edt_tether.campaign.spec import parse_spec
    from edt_tether.settings import read_document

    document = read_document(path, "SPEC")
    try:
        return parse_spec(document)
    except ParameterError as error:
        raise ParameterError(f"SPEC {path}: {error}") from None


class _Progress:
    """``cases done/total, rate, ETA`` redrawn on a terminal at most twice a second."""

    def __init__(self) -> None:
        self._last = -math.inf
        self._start_done: int | None = None

    def __call__(self, done: int, total: int, elapsed_s: float) -> None:
        if self._start_done is None:
            self._start_done = done
        if elapsed_s - self._last < 0.5 and done < total:
            return
        self._last = elapsed_s
        rate = (done - self._start_done) / elapsed_s if elapsed_s > 0.0 else 0.0
        eta = f"{(total - done) / rate:6.0f} s" if rate > 0.0 else "     ? s"
        print(f"\r  {done:>9}/{total} cases  {rate:8.0f} cases/s  ETA {eta}", end="", file=sys.stderr,
              flush=True)

    def finish(self) -> None:
        print(file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.workers is not None and args.scheduler is not None:
        parser.error("argument --workers: not allowed with --scheduler (the cluster has its workers)")
    try:
        return _run(args)
    except ParameterError as error:
        print(f"edt campaign: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("edt campaign: interrupted; finished chunks are kept, rerun to resume", file=sys.stderr)
        return EXIT_INTERRUPTED


def _run(args: argparse.Namespace) -> int:
    from edt_tether.campaign.engine import (
        close_client,
        open_client,
        prepare_directory,
        run_campaign,
        warm_up,
    )

    spec = load_spec(args.spec)
    out = Path(args.out)
    prepare_directory(spec, out)
    show = sys.stderr.isatty() and not args.no_progress
    progress = _Progress() if show else None
    started = time.perf_counter()
    client, workers = open_client(args.workers or os.cpu_count() or 1, args.scheduler)
    try:
        warm_up(client, spec)
        startup_s = time.perf_counter() - started
        run = run_campaign(spec, out, client, workers, args.scheduler, progress, startup_s)
    finally:
        if progress is not None:
            progress.finish()
        close_client(client)
    if run.interrupted:
        print(f"edt campaign: interrupted after {run.summary['cases_done']} of {spec.cases} cases; "
              "finished chunks are kept, rerun to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    if run.failed_chunks:
        for text in run.failed_chunks:
            print(f"edt campaign: error: chunk failed: {text}", file=sys.stderr)
        print(f"edt campaign: {len(run.failed_chunks)} chunk(s) failed; the others are kept in {out}/chunks; "
              "rerun to retry them", file=sys.stderr)
        return EXIT_FAILED
    if not args.no_plots:
        from edt_tether.campaign.plots import draw

        for path in draw(spec, out):
            if not args.json:
                print(f"wrote {path}")
    summary = run.summary
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{summary['cases']} cases: {summary['ok']} ok, {summary['converged']} converged, "
              f"{summary['failed']} failed; {summary['cases_run']} run in {summary['wall_time_s']:.1f} s "
              f"({summary['trajectories_per_s']:.0f} per s) on {summary['workers']} worker(s)")
        print(f"wrote {out / 'results.parquet'} and {out / 'summary.json'}")
    return EXIT_OK
