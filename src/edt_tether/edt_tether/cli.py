"""`edt`: the project's command line.

JSON output (``--json``) is a contract for scripts; everything else is for people. Bad
arguments exit with status 2 and one line naming the argument.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any

from edt_tether.model.errors import ParameterError

EXIT_USAGE = 2
#: Commands with their own parser (ROS system, graph and recording tools):
#: command -> (module, function, one-line help for ``edt --help``).
_TOOLS = {
    "campaign": ("edt_tether.campaign.command", "main",
                 "run a campaign SPEC (grid x Monte Carlo samples) on Dask distributed into Parquet"),
    "launch": ("edt_tether.tools.launch_cli", "main",
               "run a scenario on the three ROS 2 nodes as separate processes (lockstep or realtime)"),
    "record": ("edt_tether.tools.record", "main", "record topics to a rosbag2-compatible MCAP file"),
    "echo": ("edt_tether.tools.echo", "main", "print the messages of a topic, like ros2 topic echo"),
    "topics": ("edt_tether.tools.graph", "topics_main", "list topics with types, publishers, subscribers"),
    "plot": ("edt_tether.tools.plot", "main", "plot x_A, y_A, Res and tension from an MCAP recording"),
    "inject": ("edt_tether.tools.inject", "main", "drop, delay, freeze or perturb a loop topic's messages"),
}
#: ``edt simulate`` flag -> scenario key (:data:`edt_tether.settings.SCENARIO` defines each).
SIMULATE_FLAGS = {
    "--controller": "controller", "--from-res-u": "from_res_u_ohm", "--to-res-u": "to_res_u_ohm",
    "--quadrant": "quadrant", "--to-quadrant": "to_quadrant", "--maneuver-time": "maneuver_time_s",
    "--duration": "duration_s", "--initial-offset": "initial_offset_m",
    "--initial-velocity": "initial_velocity_m_s", "--poles": "poles_per_s", "--linear-gain": "linear_gain",
    "--k1": "k1_per_s", "--k2": "k2_per_s2", "--actuator": "actuator", "--control-period": "control_period_s",
    "--mass": "tether.subsatellite_mass_kg", "--max-current": "tether.max_current_a",
    "--schedule-margin": "schedule_margin",
}
#: ``edt attraction`` scenario flags (the map's own flags are its parser's).
ATTRACTION_FLAGS = {"--linear-gain": "linear_gain", "--poles": "poles_per_s",
                    "--mass": "tether.subsatellite_mass_kg", "--max-current": "tether.max_current_a",
                    "--duration": "duration_s", "--actuator": "actuator",
                    "--control-period": "control_period_s"}
#: Exit statuses of every ``edt`` command (docs/cli.md).
EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_INTERRUPTED = 130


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


def setting_type(key: str, element: bool = False):
    """An argparse ``type`` that reads a flag's text as the scenario key's value
    (:meth:`edt_tether.settings.Setting.parse`); ``element``: one element of a list key."""
    from edt_tether.settings import Setting, setting

    definition = setting(key)
    if element:
        definition = Setting(key, float, definition.description, definition.unit, definition.low,
                             definition.high, definition.low_open, definition.high_open)

    def parse(text: str) -> Any:
        try:
            return definition.parse(text)
        except ParameterError:
            raise argparse.ArgumentTypeError(f"must be {definition.allowed()}, got {text}") from None
    parse.__name__ = key
    return parse


def check_output_path(path: str, flag: str) -> None:
    """Refuse an output file that cannot be written, before the run starts.

    Raises
    ------
    ParameterError
        ``argument <flag>: cannot write <path>: <reason>``.
    """
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    reason = None
    if target.is_dir():
        reason = "it is a directory"
    elif not parent.is_dir():
        reason = f"no directory {parent}"
    elif not os.access(parent, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
        reason = "permission denied"
    if reason is not None:
        raise ParameterError(f"argument {flag}: cannot write {path}: {reason}")


def check_output_dir(path: str, flag: str) -> None:
    """Create the output directory ``path`` (and its parents) or refuse it, before a run.

    Raises
    ------
    ParameterError
        ``argument <flag>: cannot write <path>: <reason>``.
    """
    target = Path(path)
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(f"argument {flag}: cannot write {path}: {error.strerror or error}") from None
    if not os.access(target, os.W_OK):
        raise ParameterError(f"argument {flag}: cannot write {path}: permission denied")


def write_outputs(writers: list[tuple[str, str, Any]]) -> dict[str, str]:
    """Run every ``(flag, path, write)``; the one-line error of each that failed, by flag."""
    errors = {}
    for flag, path, write in writers:
        try:
            write(path)
        except OSError as error:
            errors[flag] = f"argument {flag}: could not write {path}: {error.strerror or error}"
    return errors


def _equilibria(args: argparse.Namespace) -> int:
    from edt_tether.model.equilibria import find_equilibria
    from edt_tether.model.parameters import TetherParameters

    params = TetherParameters(subsatellite_mass_kg=args.mass)
    if args.res_u is None:
        raise ParameterError("argument --res-u is required")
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


def load_scenario_file(path: str) -> dict[str, Any]:
    """The scenario mapping of a YAML or JSON file (its ``launch:`` mapping removed).

    Raises
    ------
    ParameterError
        Naming the file, if it cannot be read, is not UTF-8, not YAML/JSON or not a mapping.
    """
    from edt_tether.settings import read_scenario_document

    document = read_scenario_document(path)
    document.pop("launch", None)
    return document


def scenario_from_args(args: argparse.Namespace, flags: dict[str, str]):
    """The scenario of ``--scenario FILE`` (if given) with the flags the user gave over it.

    An error names the flag or the file the offending value came from. Without
    ``--duration``, a ``--maneuver-time`` given on the command line makes the run last the
    maneuver plus 30,000 s (unless the file sets ``duration_s``).
    """
    from edt_tether.scenario import Scenario
    from edt_tether.settings import flatten

    source = getattr(args, "scenario", None)
    document = load_scenario_file(source) if source else {}
    try:
        values: dict[str, Any] = flatten(document)
    except ParameterError as error:  # an empty or doubled key, named with the file
        raise ParameterError(_named(str(error), {}, source)) from None
    file_keys = set(values)
    given = {}
    for flag, key in flags.items():
        dest = flag.lstrip("-").replace("-", "_")
        if hasattr(args, dest):
            given[key] = flag
            value = getattr(args, dest)
            values[key] = list(value) if isinstance(value, (list, tuple)) else value
    if "maneuver_time_s" in given and "duration_s" not in given and "duration_s" not in file_keys:
        values["duration_s"] = values["maneuver_time_s"] + 30000.0
    try:
        return Scenario.from_dict(values)
    except ParameterError as error:
        raise ParameterError(_named(str(error), given, source)) from None


#: Keys whose values decide whether a Res_u has an equilibrium (besides the Res_u itself).
_EQUILIBRIUM_KEYS = ("quadrant", "to_quadrant")


def _named(message: str, given: dict[str, str], source: str | None) -> str:
    """The core's message, prefixed by the flag or file its key came from.

    A message about a key the user did not give (a default Res_u without an equilibrium for
    the ``--mass`` given) names the flags the user gave that decide it."""
    key = message.split(" ", 1)[0].rstrip(":")
    aliases = {"poles": "poles_per_s"}
    key = aliases.get(key, key)
    if key in given:
        return f"argument {given[key]}: {message}"
    if source:
        return f"scenario file {source}: {message}"
    deciding = [flag for name, flag in given.items()
                if name.startswith("tether.") or name in _EQUILIBRIUM_KEYS]
    if deciding:
        return f"argument {'/'.join(deciding)}: {message} (the default {key})"
    return message


def _simulate(args: argparse.Namespace) -> int:
    from edt_tether.scenario import build
    from edt_tether.simulation import simulate

    scenario = scenario_from_args(args, SIMULATE_FLAGS)
    for flag in ("--csv", "--summary"):
        path = getattr(args, flag.lstrip("-"))
        if path:
            check_output_path(path, flag)
    try:
        setup = build(scenario)
    except ParameterError as error:
        given = {key: flag for flag, key in SIMULATE_FLAGS.items()
                 if hasattr(args, flag.lstrip("-").replace("-", "_"))}
        raise ParameterError(_named(str(error), given, getattr(args, "scenario", None))) from None
    result = simulate(setup)
    summary = result.summary()
    text = json.dumps(summary, indent=2)
    writers = []
    if args.csv:
        writers.append(("--csv", args.csv, result.write_csv))
    if args.summary:
        writers.append(("--summary", args.summary,
                        lambda path: Path(path).write_text(text + "\n", encoding="utf-8")))
    errors = write_outputs(writers)
    if args.json:
        print(text)
    else:
        _print_run(summary, setup)
    for message in errors.values():
        print(f"edt simulate: error: {message}", file=sys.stderr)
    return EXIT_RUN_FAILED if errors or not summary["ok"] else EXIT_OK


def _print_run(summary: dict[str, Any], setup: Any) -> None:
    scenario, target = setup.scenario, setup.target
    print(f"{scenario.controller}: Res_u {scenario.from_res_u_ohm:g} -> {scenario.to_res_u_ohm:g} ohm, "
          f"quadrant {scenario.quadrant} -> {scenario.target_quadrant}, target "
          f"({target.x_m:.1f}, {target.y_m:.1f}) m")
    print(f"  {'converged' if summary['converged'] else 'NOT converged'}"
          + (f"; failure: {summary['failure']}" if summary["failure"] else ""))
    if not summary["steps"]:
        print("  no control step completed")
        return
    peak = summary["y_peak_to_peak_after_maneuver_m"]
    print(f"  final error {summary['final_error_m']:.3f} m, y peak-to-peak after maneuver "
          + ("n/a (run ended first)" if peak is None else f"{peak:.2f} m"))
    commanded = summary["res_u_commanded_min_ohm"]
    print(f"  Res_total applied {summary['res_total_min_ohm']:.2f} .. "
          f"{summary['res_total_max_ohm']:.2f} ohm; "
          f"min commanded Res_u {commanded:.2f} ohm; "
          f"{summary['infeasible_command_count']} infeasible commands; "
          f"peak |I| {summary['current_max_abs_a']:.3f} A")
    print(f"  {summary['steps']} control steps in {summary['wall_time_s']:.3f} s wall time")


def _attraction(args: argparse.Namespace) -> int:
    from edt_tether.analysis.attraction import MapRequest, compute_maps, write_outputs
    from edt_tether.batch import prepare

    if args.res_u is None or args.quadrant is None:
        raise ParameterError("arguments --res-u and --quadrant are required")
    base = {}
    for flag, key in ATTRACTION_FLAGS.items():
        dest = flag.lstrip("-").replace("-", "_")
        if hasattr(args, dest):
            value = getattr(args, dest)
            base[key] = list(value) if isinstance(value, (list, tuple)) else value
    gain = base.pop("linear_gain", "poles")
    request = MapRequest(args.res_u, args.quadrant, gain, args.plane, args.extent, args.resolution, base)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(f"argument --out: cannot create {out}: {error.strerror or error}") from None
    from edt_tether.scenario import Scenario

    try:
        prepare(Scenario.from_dict(request.base_scenario()))  # no equilibrium: one line, before any cell
    except ParameterError as error:
        raise ParameterError(_named(str(error), {"from_res_u_ohm": "--res-u", "to_res_u_ohm": "--res-u",
                                                 "quadrant": "--quadrant"}, None)) from None
    (attraction,) = compute_maps([request])
    summary = write_outputs(attraction, out)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"linear law ({gain} gain) about Res_u = {args.res_u:g} ohm, quadrant {args.quadrant}, "
              f"{args.plane} plane: {summary['cells']} cells, {summary['settled_fraction']:.1%} settled, "
              f"largest settled radius {summary['largest_settled_radius_m']:.4g} m")
        print(f"wrote {out / 'attraction.png'}, {out / 'cells.parquet'}, {out / 'attraction.json'}")
    return EXIT_OK


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity; ``os.cpu_count()`` where that is unknown)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _reproduce(args: argparse.Namespace) -> int:
    from edt_tether.analysis.reproduce import reproduce

    check_output_dir(args.out, "--out")
    claims = reproduce(Path(args.out), quick=args.quick, progress=not args.no_progress,
                       threads=args.threads or available_cores())
    for claim in claims:
        print(f"{claim.verdict:>16}  {claim.claim_id}")
    print(f"wrote {Path(args.out) / 'REPORT.md'}")
    return 0


#: Metavar and help of the scenario flags (the allowed values come from the settings).
_FLAG_TEXT = {
    "--controller": ("LAW", "control law"), "--from-res-u": ("OHM", "start at this Res_u's equilibrium"),
    "--to-res-u": ("OHM", "target equilibrium's Res_u"), "--quadrant": ("Q", "quadrant of the start"),
    "--to-quadrant": ("Q", "target quadrant if different (cross-quadrant maneuver)"),
    "--maneuver-time": ("S", "duration of x_Ad(t); without --duration the run lasts it + 30000 s"),
    "--duration": ("S", "simulated time"), "--initial-offset": (("DX", "DY"), "offset from the start"),
    "--initial-velocity": (("DXDOT", "DYDOT"), "rates of A at t = 0"),
    "--linear-gain": ("GAIN", "gain of the linear laws"),
    "--schedule-margin": ("F", "scheduled: fraction of a stage's verified entry ball"),
    "--poles": ("P", "closed-loop poles of the linear law"), "--k1": ("K1", "K1 of Eq. (32)"),
    "--k2": ("K2", "K2 of Eq. (32)"), "--actuator": ("KIND", "actuator model"),
    "--control-period": ("S", "control period"), "--mass": ("KG", "subsatellite mass m_A"),
    "--max-current": ("A", "plasma contactor's current limit"),
}


def add_scenario_flags(parser: argparse.ArgumentParser, flags: dict[str, str]) -> None:
    """The scenario flags, each parsed by its key's setting; absent flags stay unset."""
    from edt_tether.settings import setting

    for flag, key in flags.items():
        definition = setting(key)
        metavar, text = _FLAG_TEXT[flag]
        help_text = f"{text} ({definition.allowed()}; key {key})"
        if definition.kind is list:
            parser.add_argument(flag, type=setting_type(key, element=True), nargs=definition.length,
                                metavar=metavar if isinstance(metavar, tuple) else metavar,
                                default=argparse.SUPPRESS, help=help_text)
        else:
            parser.add_argument(flag, type=setting_type(key), metavar=metavar, default=argparse.SUPPRESS,
                                help=help_text)


def bounded_integer(name: str, low: int, high: int):
    """An argparse ``type`` for an integer in [low, high]; errors say the range."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer in [{low}, {high}], got {text}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be an integer in [{low}, {high}], got {text}")
        return value
    parse.__name__ = name
    return parse


def _allowed(key: str) -> str:
    from edt_tether.settings import setting

    return setting(key).allowed()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="edt", description="Electrodynamic tether control (Mankala & Agrawal).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    eq = sub.add_parser("equilibria", help="relative equilibria for a control resistance (Sec. III)")
    eq.add_argument("--res-u", type=setting_type("from_res_u_ohm"), default=None, metavar="OHM",
                    help="control resistance Res_u (required; "
                    f"{_allowed('from_res_u_ohm')})")
    eq.add_argument("--mass", type=setting_type("tether.subsatellite_mass_kg"), default=30.0, metavar="KG",
                    help=f"subsatellite mass m_A (default 30; {_allowed('tether.subsatellite_mass_kg')})")
    eq.add_argument("--json", action="store_true", help="machine-readable output")
    eq.set_defaults(handler=_equilibria)

    sim = sub.add_parser("simulate", help="closed-loop run offline (Secs. IV-V)",
                         description="A closed-loop run offline. Flags override --scenario FILE; "
                         "unset keys take the paper's Fig. 8 values.")
    sim.add_argument("--scenario", metavar="FILE",
                     help="scenario file (YAML or JSON, the keys of docs/cli.md)")
    add_scenario_flags(sim, SIMULATE_FLAGS)
    sim.add_argument("--json", action="store_true")
    sim.add_argument("--csv", metavar="FILE", help="write the sampled trajectory as CSV")
    sim.add_argument("--summary", metavar="FILE", help="also write the JSON summary to FILE")
    sim.set_defaults(handler=_simulate)

    att = sub.add_parser("attraction", help="domain-of-attraction map of the linear law about an equilibrium",
                         description="Runs the linear law from every cell of a grid of initial offsets "
                         "(a campaign) and writes attraction.png, cells.parquet and attraction.json.")
    att.add_argument("--res-u", type=setting_type("from_res_u_ohm"), default=None, metavar="OHM",
                     help=f"Res_u of the equilibrium (required; {_allowed('from_res_u_ohm')})")
    att.add_argument("--quadrant", type=setting_type("quadrant"), default=None, metavar="Q",
                     help=f"quadrant of the equilibrium (required; {_allowed('quadrant')})")
    att.add_argument("--plane", choices=("xy", "y-ydot", "x-xdot"), default="xy",
                     help="the plane of initial conditions (default xy; rate axes span +-extent*w m/s)")
    att.add_argument("--extent", type=finite_number("extent", positive=True, unit="m"), default=1000.0,
                     metavar="M", help="half-width of the map (m; default 1000)")
    att.add_argument("--resolution", type=bounded_integer("resolution", 2, 201), default=21, metavar="N",
                     help="cells per axis (an integer in [2, 201]; default 21)")
    att.add_argument("--out", required=True, metavar="DIR")
    att.add_argument("--json", action="store_true", help="print attraction.json")
    add_scenario_flags(att, ATTRACTION_FLAGS)
    att.set_defaults(handler=_attraction)

    rep = sub.add_parser("reproduce", help="the paper's figures and a claim-by-claim report")
    rep.add_argument("--out", required=True, metavar="DIR")
    rep.add_argument("--quick", action="store_true", help="coarser sweeps (~10 s here)")
    rep.add_argument("--no-progress", action="store_true")
    rep.add_argument("--threads", type=bounded_integer("threads", 1, 256), default=None, metavar="N",
                     help=f"threads of the compiled kernels, and processes drawing the figures "
                          f"(default: the cores, {available_cores()} here)")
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
        print(f"edt {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"edt {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
