"""`edt`: the project's command line.

JSON output (``--json``) is a contract for scripts; everything else is for people. Bad
arguments exit with status 2 and one line naming the argument.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

from edt_tether.model.errors import ParameterError

EXIT_USAGE = 2
#: Commands with their own parser (ROS system, graph and recording tools):
#: command -> (module, function, one-line help for ``edt --help``).
_TOOLS = {
    "launch": ("edt_tether.tools.launcher", "main",
               "run a scenario on the three ROS 2 nodes as separate processes (lockstep or realtime)"),
    "record": ("edt_tether.tools.record", "main", "record topics to a rosbag2-compatible MCAP file"),
    "echo": ("edt_tether.tools.echo", "main", "print the messages of a topic, like ros2 topic echo"),
    "topics": ("edt_tether.tools.graph", "topics_main", "list topics with types, publishers, subscribers"),
    "plot": ("edt_tether.tools.plot", "main", "plot x_A, y_A, Res and tension from an MCAP recording"),
    "inject": ("edt_tether.tools.inject", "main", "drop, delay, freeze or perturb a loop topic's messages"),
}
#: Scenario field -> command-line flag, so that a core error names what the user typed.
_FLAGS = {
    "from_res_u_ohm": "--from-res-u", "to_res_u_ohm": "--to-res-u", "maneuver_time_s": "--maneuver-time",
    "duration_s": "--duration", "control_period_s": "--control-period", "poles": "--poles",
    "k1_per_s": "--k1", "k2_per_s2": "--k2", "subsatellite_mass_kg": "--mass",
    "res_u_ohm": "--res-u", "initial_offset_m": "--initial-offset",
}


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line on stderr and exit status 2."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse's own pattern for negative numbers has no exponent, so "--poles -2.5e-3 ..."
        # was read as an unknown option; accept scientific notation as a negative number.
        self._negative_number_matcher = re.compile(r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$")

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def finite_number(name: str, positive: bool = False, non_negative: bool = False,
                  high: float | None = None, unit: str = ""):
    """An argparse ``type`` for a finite float; errors say what is allowed (``unit`` appended).

    ``high`` bounds the value to [0, high] (the message then gives that range).
    """
    suffix = f" {unit}" if unit else ""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if high is not None and not 0.0 <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [0, {high:g}]{suffix}, got {text}")
        if positive and value <= 0.0:
            raise argparse.ArgumentTypeError(f"must be > 0{suffix}, got {text}")
        if non_negative and value < 0.0:
            raise argparse.ArgumentTypeError(f"must be >= 0{suffix}, got {text}")
        return value
    parse.__name__ = name
    return parse


def _equilibria(args: argparse.Namespace) -> int:
    from edt_tether.model.equilibria import find_equilibria
    from edt_tether.model.parameters import TetherParameters

    params = TetherParameters(subsatellite_mass_kg=args.mass)
    found = find_equilibria(args.res_u, params)
    payload = {
        "res_i_ohm": params.inherent_resistance_ohm,
        "b0_tesla": params.field_tesla,
        "res_u_ohm": args.res_u,
        "mass_kg": args.mass,
        "equilibria": [
            {
                "quadrant": e.quadrant,
                "x_m": e.x_m,
                "y_m": e.y_m,
                "tension_n": e.tension_n,
                "current_a": e.current_a,
                "alpha_rad": e.alpha_rad,
                "eigenvalues": [[float(v.real), float(v.imag)] for v in e.linearization.eigenvalues],
                "unstable": e.unstable,
                "controllable": e.linearization.controllable,
            }
            for e in found
        ],
    }
    if args.json:
        print(json.dumps(payload, indent=2))
        return 0
    print(f"Res_u = {args.res_u:g} ohm, m_A = {args.mass:g} kg, Res_i = {payload['res_i_ohm']:.2f} ohm, "
          f"B0 = {payload['b0_tesla']:.5e} T")
    if not found:
        print("no relative equilibrium in quadrants 3 and 4")
    for e in payload["equilibria"]:
        worst = max(re for re, _ in e["eigenvalues"])
        print(f"  quadrant {e['quadrant']}: x_A = {e['x_m']:9.1f} m  y_A = {e['y_m']:9.1f} m  "
              f"T = {e['tension_n']:.4f} N  I = {e['current_a']:+.3f} A  "
              f"alpha = {e['alpha_rad']:.4f} rad  max Re(eig) = {worst:+.3e} 1/s  "
              f"{'unstable' if e['unstable'] else 'stable'}, "
              f"{'controllable' if e['controllable'] else 'NOT controllable'}")
    return 0


def _scenario_from_args(args: argparse.Namespace):
    from edt_tether.model.parameters import TetherParameters
    from edt_tether.scenario import Scenario

    values: dict[str, Any] = {
        "controller": args.controller,
        "from_res_u_ohm": args.from_res_u,
        "to_res_u_ohm": args.to_res_u,
        "quadrant": args.quadrant,
        "to_quadrant": args.to_quadrant,
        "maneuver_time_s": args.maneuver_time,
        "duration_s": args.duration if args.duration is not None else args.maneuver_time + 30000.0,
        "initial_offset_m": tuple(args.initial_offset),
        "actuator": args.actuator,
        "control_period_s": args.control_period,
        "tether": TetherParameters(subsatellite_mass_kg=args.mass),
    }
    if args.poles is not None:
        values["poles_per_s"] = tuple(args.poles)
    if args.k1 is not None:
        values["k1_per_s"] = args.k1
    if args.k2 is not None:
        values["k2_per_s2"] = args.k2
    return Scenario(**values)


def _simulate(args: argparse.Namespace) -> int:
    from edt_tether.scenario import build
    from edt_tether.simulation import simulate

    setup = build(_scenario_from_args(args))
    result = simulate(setup)
    summary = result.summary()
    if args.csv:
        result.write_csv(args.csv)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        target = setup.target
        print(f"{args.controller}: Res_u {args.from_res_u:g} -> {args.to_res_u:g} ohm, quadrant "
              f"{setup.scenario.quadrant} -> {setup.scenario.target_quadrant}, target "
              f"({target.x_m:.1f}, {target.y_m:.1f}) m")
        print(f"  {'converged' if summary['converged'] else 'NOT converged'}"
              + (f"; failure: {summary['failure']}" if summary["failure"] else ""))
        peak = summary["y_peak_to_peak_after_maneuver_m"]
        print(f"  final error {summary['final_error_m']:.3f} m, y peak-to-peak after maneuver "
              + ("n/a (run ended first)" if peak is None else f"{peak:.2f} m"))
        print(f"  Res_total applied {summary['res_total_min_ohm']:.2f} .. "
              f"{summary['res_total_max_ohm']:.2f} ohm; "
              f"min commanded Res_u {summary['res_u_commanded_min_ohm']:.2f} ohm; "
              f"{summary['infeasible_command_count']} infeasible commands")
        print(f"  {summary['steps']} control steps in {summary['wall_time_s']:.3f} s wall time")
    return 0 if summary["ok"] else 1


def _reproduce(args: argparse.Namespace) -> int:
    from edt_tether.analysis.reproduce import reproduce

    claims = reproduce(Path(args.out), quick=args.quick, progress=not args.no_progress)
    for claim in claims:
        print(f"{claim.verdict:>16}  {claim.claim_id}")
    print(f"wrote {Path(args.out) / 'REPORT.md'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="edt", description="Electrodynamic tether control (Mankala & Agrawal).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    eq = sub.add_parser("equilibria", help="relative equilibria for a control resistance (Sec. III)")
    eq.add_argument("--res-u", type=finite_number("--res-u", non_negative=True), required=True,
                    metavar="OHM", help="control resistance Res_u (ohm, >= 0)")
    eq.add_argument("--mass", type=finite_number("--mass", positive=True), default=30.0, metavar="KG",
                    help="subsatellite mass m_A (kg, > 0; default 30)")
    eq.add_argument("--json", action="store_true", help="machine-readable output")
    eq.set_defaults(handler=_equilibria)

    sim = sub.add_parser("simulate", help="closed-loop run offline (Secs. IV-V)")
    sim.add_argument("--controller", choices=("linear", "fl", "hybrid"), default="fl")
    sim.add_argument("--from-res-u", type=finite_number("--from-res-u", non_negative=True), default=10.0,
                     metavar="OHM", help="start at this Res_u's equilibrium (default 10)")
    sim.add_argument("--to-res-u", type=finite_number("--to-res-u", non_negative=True), default=50.0,
                     metavar="OHM", help="target equilibrium's Res_u (default 50)")
    sim.add_argument("--quadrant", type=int, choices=(3, 4), default=3)
    sim.add_argument("--to-quadrant", type=int, choices=(3, 4), default=None,
                     help="target quadrant if different (cross-quadrant maneuver)")
    sim.add_argument("--maneuver-time", type=finite_number("--maneuver-time", positive=True),
                     default=30000.0, metavar="S", help="duration of x_Ad(t) (s, default 30000)")
    sim.add_argument("--duration", type=finite_number("--duration", positive=True), default=None,
                     metavar="S", help="simulated time (s, default maneuver time + 30000)")
    sim.add_argument("--initial-offset", type=finite_number("--initial-offset"), nargs=2,
                     default=(0.0, 0.0), metavar=("DX", "DY"), help="offset from the start (m)")
    sim.add_argument("--poles", type=finite_number("--poles"), nargs=4, default=None,
                     metavar="P", help="closed-loop poles of the linear law (1/s)")
    sim.add_argument("--k1", type=finite_number("--k1", positive=True), default=None,
                     help="K1 of Eq. (32) (1/s)")
    sim.add_argument("--k2", type=finite_number("--k2", positive=True), default=None,
                     help="K2 of Eq. (32) (1/s^2)")
    sim.add_argument("--actuator", choices=("ideal", "potentiometer"), default="ideal")
    sim.add_argument("--control-period", type=finite_number("--control-period", positive=True),
                     default=10.0, metavar="S")
    sim.add_argument("--mass", type=finite_number("--mass", positive=True), default=30.0, metavar="KG")
    sim.add_argument("--json", action="store_true")
    sim.add_argument("--csv", metavar="FILE", help="write the sampled trajectory as CSV")
    sim.set_defaults(handler=_simulate)

    rep = sub.add_parser("reproduce", help="the paper's figures and a claim-by-claim report")
    rep.add_argument("--out", required=True, metavar="DIR")
    rep.add_argument("--quick", action="store_true", help="coarser sweeps (about a minute)")
    rep.add_argument("--no-progress", action="store_true")
    rep.set_defaults(handler=_reproduce)
    for name, (_, _, text) in _TOOLS.items():
        # listed for --help only: main() hands these commands to their own parser
        sub.add_parser(name, help=f"{text} (edt {name} --help)", add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] and argv[0] in _TOOLS:
        module, function, _ = _TOOLS[argv[0]]
        return getattr(importlib.import_module(module), function)(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except ParameterError as error:
        message = str(error)
        for field, flag in _FLAGS.items():
            if message.startswith(field):
                message = f"argument {flag}: {message}"
                break
        print(f"edt {args.command}: error: {message}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
