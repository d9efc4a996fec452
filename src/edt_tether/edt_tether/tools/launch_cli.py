"""The ``edt launch`` command line over :func:`edt_tether.tools.launcher.run_launch`.

Arguments (checked before anything starts: an unwritable output file, a bad scenario, a bad
``--kill`` are exit 2 with one line naming it), the run, then the summary on stdout (``--json``:
``edt simulate``'s keys) and the output files. A run that ends early with a partial result
still writes what it has, marked partial. Exit codes: :mod:`edt_tether.contract` (listed in
:mod:`edt_tether.tools.launcher`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from edt_tether.contract import EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED, EXIT_USAGE, normalize_namespace
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import build
from edt_tether.tools.faults import POLICIES, parse_kill
from edt_tether.tools.launcher import DEFAULT_TIMEOUT_S, LaunchError, LaunchOutcome, run_launch
from edt_tether.tools.node_params import DEFAULT_REAL_TIME_FACTOR, MODES
from edt_tether.tools.processes import DISCOVERY_PROFILE_VARIABLE, discovery_profile
from edt_tether.tools.scenario_files import load_launch_file


def write_plot(outcome: LaunchOutcome, path: str | os.PathLike) -> Path:
    """x_A with x_Ad, y_A and Res of the run as PNG (the layout of the paper's Figs. 8-10)."""
    from edt_tether.analysis.figures import time_series
    from edt_tether.analysis.maneuvers import Run, run_metrics

    scenario = outcome.result.setup.scenario
    title = (f"edt launch ({outcome.mode}): {scenario.controller}, Res_u {scenario.from_res_u_ohm:g} -> "
             f"{scenario.to_res_u_ohm:g} ohm, quadrant {scenario.quadrant}")
    run = Run(f"ROS {outcome.mode}", outcome.result, run_metrics(outcome.result))
    return time_series([run], title, Path(path))


def build_parser() -> argparse.ArgumentParser:
    from edt_tether.cli import _Parser

    parser = _Parser(prog="edt launch", description="Run a scenario on the three ROS 2 nodes "
                     "(separate processes) and summarise it like `edt simulate`.")
    parser.add_argument("scenario", nargs="?", metavar="SCENARIO.yaml",
                        help="scenario file (Scenario keys; default: the paper's Fig. 8 maneuver)")
    parser.add_argument("--mode", choices=MODES, default="lockstep")
    parser.add_argument("--namespace", default="/", metavar="NS",
                        help="ROS namespace of the run: the nodes, the loop topics and the action "
                        "(/NS/edt/tether_state, /NS/maneuver) and their sim time (/NS/clock); "
                        "/diagnostics stays global. "
                        "Runs in different namespaces share a ROS domain (default: /)")
    parser.add_argument("--real-time-factor", type=float, default=DEFAULT_REAL_TIME_FACTOR, metavar="X",
                        help="realtime mode: sim seconds per wall second "
                        f"(default {DEFAULT_REAL_TIME_FACTOR:g})")
    parser.add_argument("--record", metavar="FILE.mcap",
                        help="record the loop topics, /clock and /diagnostics (rosbag2-compatible MCAP)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON (edt simulate's keys)")
    parser.add_argument("--summary", metavar="FILE", help="also write the JSON summary to FILE")
    parser.add_argument("--plot", metavar="FILE.png", help="plot x_A, y_A and Res to a PNG")
    parser.add_argument("--csv", metavar="FILE", help="write the sampled trajectory as CSV")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, metavar="S",
                        help=f"stop after this wall time (default {DEFAULT_TIMEOUT_S:g} s)")
    parser.add_argument("--log-dir", metavar="DIR",
                        help="parameter files and node logs (default: a new temporary directory)")
    parser.add_argument("--on-node-exit", choices=POLICIES, default=None,
                        help="when the controller or actuator exits: stop the run (exit 3) or respawn "
                        "it (default: the scenario file's launch.on_node_exit, else stop)")
    parser.add_argument("--max-respawns", type=int, default=None, metavar="N",
                        help="respawns per node before the run stops (default: launch.max_respawns, else 3)")
    parser.add_argument("--kill", action="append", default=[], metavar="NODE@SIM_TIME[:SIGNAL]",
                        help="kill a node once the run reaches a sim time, e.g. controller_node@10000 "
                        "(repeatable; adds to the scenario file's launch.faults)")
    return parser


#: The output flags of edt launch, checked before anything starts (as edt simulate's).
OUTPUT_FLAGS = ("--record", "--summary", "--csv", "--plot")


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse an output file that cannot be written before any process starts (ParameterError)."""
    from edt_tether.cli import check_output_path

    for flag in OUTPUT_FLAGS:
        path = getattr(args, flag.lstrip("-"))
        if path:
            check_output_path(path, flag)


def _write_outputs(args: argparse.Namespace, outcome: LaunchOutcome) -> tuple[list[str], list[str]]:
    """``--summary``, ``--csv`` and ``--plot`` of ``outcome``: the files written, and the
    one-line errors (naming the flag and the file) of those that could not be."""
    from edt_tether.cli import write_outputs

    writers = []
    if args.summary:
        text = json.dumps(outcome.summary, indent=2) + "\n"
        writers.append(("--summary", args.summary,
                        lambda path: Path(path).write_text(text, encoding="utf-8")))
    if args.csv:
        writers.append(("--csv", args.csv, outcome.result.write_csv))
    if args.plot and outcome.result.time_s:
        writers.append(("--plot", args.plot, lambda path: write_plot(outcome, path)))
    errors = write_outputs(writers)
    return [path for flag, path, _write in writers if flag not in errors], list(errors.values())


def _report_write_errors(errors: list[str]) -> None:
    for message in errors:
        print(f"edt launch: error: {message}", file=sys.stderr)


def _raise_interrupt(_signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    # SIGINT too: a shell starts background jobs with SIGINT ignored, and the nodes must be
    # stopped by the launcher whatever signal ends it.
    previous = {sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("edt launch: interrupted; every node stopped", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if not (math.isfinite(args.real_time_factor) and 1.0e-3 <= args.real_time_factor <= 1.0e6):
        parser.error(f"argument --real-time-factor: {args.real_time_factor!r} must be in [0.001, 1e6]")
    if not (math.isfinite(args.timeout) and args.timeout > 0.0):
        parser.error(f"argument --timeout: {args.timeout!r} must be > 0")
    try:
        namespace = normalize_namespace(args.namespace)
    except ValueError as error:
        parser.error(f"argument --namespace: {error}")
    try:
        _check_outputs(args)
        scenario, plan = load_launch_file(args.scenario)
        plan = replace(plan, kills=plan.kills + tuple(parse_kill(text) for text in args.kill),
                       on_node_exit=args.on_node_exit or plan.on_node_exit,
                       max_respawns=plan.max_respawns if args.max_respawns is None else args.max_respawns)
    except ParameterError as error:
        print(f"edt launch: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    try:
        setup = build(scenario)
    except ParameterError as error:  # named as edt simulate names it: by the file it came from
        source = f"scenario file {args.scenario}: " if args.scenario else ""
        print(f"edt launch: error: {source}{error}", file=sys.stderr)
        return EXIT_USAGE
    if not os.environ.get(DISCOVERY_PROFILE_VARIABLE):
        # this process's participant announces itself as often as the nodes' (read at rclpy.init)
        os.environ[DISCOVERY_PROFILE_VARIABLE] = str(discovery_profile(tempfile.mkdtemp(prefix="edt_dds_")))
    try:
        outcome = run_launch(setup, args.mode, args.real_time_factor, args.timeout,
                             log_dir=args.log_dir, progress=not args.json, record_path=args.record,
                             live_status=sys.stderr.isatty(), plan=plan, namespace=namespace)
    except LaunchError as error:
        print(f"edt launch: error: {error}", file=sys.stderr)
        if error.outcome is not None:
            if args.json:
                print(json.dumps(error.outcome.summary, indent=2))
            written, errors = _write_outputs(args, error.outcome)
            steps = error.outcome.summary.get("steps", 0)
            print(f"edt launch: partial results ({steps} complete steps, summary marked partial)"
                  + (f" written to {', '.join(written)}" if written else "")
                  + (f"; recording {args.record}" if args.record else ""), file=sys.stderr)
            _report_write_errors(errors)
        return error.exit_code
    except ParameterError as error:  # a node value or fault refused before anything started
        print(f"edt launch: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:  # --record FILE not writable
        print(f"edt launch: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    for note in outcome.notes:
        print(f"edt launch: warning: {note}", file=sys.stderr)
    if args.json:  # without --json they were printed as they happened
        for text in outcome.events:
            print(f"edt launch: {text}", file=sys.stderr)
    summary = outcome.summary
    if args.json:  # first: a file that cannot be written loses nothing of the summary
        print(json.dumps(summary, indent=2))
    _written, errors = _write_outputs(args, outcome)
    _report_write_errors(errors)
    if not args.json:
        verdict = "converged" if summary["converged"] else "NOT converged"
        print(f"{summary['controller']} ({outcome.mode}): {verdict}"
              + (f"; failure: {summary['failure']}" if summary["failure"] else ""))
        if summary["steps"]:
            rate = "" if outcome.steps_per_s is None else f" ({outcome.steps_per_s:.0f} steps/s)"
            print(f"  final error {summary['final_error_m']:.3f} m; {summary['steps']} steps in "
                  f"{summary['wall_time_s']:.2f} s wall{rate}")
    if errors and outcome.exit_code == EXIT_OK:
        return EXIT_RUN_FAILED
    return outcome.exit_code


if __name__ == "__main__":
    sys.exit(main())
