"""One definition of every value: type, unit, allowed range and meaning.

Every scenario key (``edt simulate`` flags, scenario files, campaign SPECs, ``edt launch``)
and every node parameter that is a scenario key is a :class:`Setting` of :data:`SCENARIO`,
named by its dotted key (``tether.subsatellite_mass_kg``). :class:`~edt_tether.scenario.Scenario`,
:class:`~edt_tether.model.parameters.TetherParameters` and
:class:`~edt_tether.actuator.PotentiometerConfig` validate with these, the CLI parses its flags
with them, and the nodes' parameter descriptors and checks are made from them
(:mod:`edt_tether.nodes.params`), so a value one entry point accepts every other accepts too.

Types are strict: a string is not a number, a boolean is not a number, a float is not an
integer (``3.0`` for a quadrant), a mapping is not a list. The one exception is an integer
for a float (``mass: 30``). Errors are :class:`~edt_tether.model.errors.ParameterError`
with one line: ``"<key> = <value> must be <allowed>"``.
"""

from __future__ import annotations

import functools
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from edt_tether.model.errors import ParameterError

#: Most control steps one run may have (duration_s / control_period_s): the samples of a run
#: are kept in memory (a million steps: ~200 MB, ~2 min of ``edt simulate``).
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class Setting:
    """One value: its key, type, unit, allowed values and meaning.

    ``kind`` is float, int, bool, str or list (``length`` numbers, each in the range). The
    range is [low, high], open at ``low`` if ``low_open``; ``off`` is a value outside it that
    means "off" (e.g. 0: no current limit). ``nullable``: None is allowed (``to_quadrant``).
    """

    key: str
    kind: type
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    off: float | None = None
    off_meaning: str = ""
    choices: tuple[Any, ...] = ()
    length: int | None = None
    nullable: bool = False

    @property
    def leaf(self) -> str:
        return self.key.rsplit(".", 1)[-1]

    def _range(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return (f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"
                f"{unit}")

    def allowed(self) -> str:
        """What is allowed, as a phrase: ``a number in (0, 1e+05] kg``."""
        if self.choices:
            text = "one of " + ", ".join(repr(c) if isinstance(c, str) else f"{c:g}" for c in self.choices)
        elif self.kind is bool:
            text = "true or false"
        elif self.kind is list:
            text = f"{self.length} numbers, each in {self._range()}"
        elif self.kind is str:
            text = "a string"
        else:
            noun = "an integer" if self.kind is int else "a number"
            text = f"{noun} in {self._range()}" if self.low is not None else noun
        if self.off is not None:
            text = f"{self.off:g} ({self.off_meaning}) or {text}"
        return f"null or {text}" if self.nullable else text

    def _in_range(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return not (self.high is not None and (value > self.high or (self.high_open and value == self.high)))

    def validate(self, value: Any, name: str | None = None) -> Any:
        """``value`` in canonical form (an int for a float becomes a float, a list a tuple).

        Raises
        ------
        ParameterError
            ``"<name> = <value> must be <allowed>"``, ``name`` defaulting to the key.
        """
        if value is None and self.nullable:
            return None
        canonical = self._canonical(value)
        if canonical is None:
            raise ParameterError(f"{name or self.key} = {_shown(value)} must be {self.allowed()}")
        return canonical

    def _canonical(self, value: Any) -> Any:
        """The value in canonical form, or None if it is not allowed."""
        if self.kind is bool:
            return value if isinstance(value, bool) else None
        if self.kind is str:
            return value if isinstance(value, str) and (not self.choices or value in self.choices) else None
        if self.kind is list:
            if not isinstance(value, (list, tuple)) or len(value) != self.length:
                return None
            numbers = [_number(v) for v in value]
            if any(v is None or not self._in_range(v) for v in numbers):
                return None
            return tuple(numbers)
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                return None
        elif _number(value) is None:
            return None
        number = int(value) if self.kind is int else float(value)
        if self.choices:
            return number if number in self.choices else None
        if self.off is not None and number == self.off:
            return number
        return number if self._in_range(number) else None

    def parse(self, text: str, name: str | None = None) -> Any:
        """A value given as text (a command-line flag), validated: a number as Python reads it
        (``1e9``, ``30``), ``true``/``false``, a string as it is, a list as YAML."""
        value: Any = text
        if self.kind in (int, float):
            for read in (int, float):
                try:
                    value = read(text)
                    break
                except ValueError:
                    continue
            if self.kind is float and isinstance(value, int):
                value = float(value)
        elif self.kind is bool:
            value = {"true": True, "false": False}.get(text.strip().lower(), text)
        elif self.kind is list:
            import yaml

            try:
                value = load_yaml(text)
            except yaml.YAMLError:
                value = text
        return self.validate(value, name)


def _number(value: Any) -> float | None:
    """A float for an int or float (not a bool), else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def _shown(value: Any) -> str:
    return repr(value) if isinstance(value, str) else str(value)


@functools.cache
def strict_loader() -> type:
    """A PyYAML loader with the floats of YAML 1.2 and of ROS 2 parameter files: ``1.0e9`` and
    ``1e-3`` are numbers (PyYAML's YAML 1.1 reads them as strings), ``.inf`` and ``.nan`` too.
    (Built on first use: importing PyYAML costs ~15 ms that ``edt equilibria`` does not need.)"""
    import yaml

    class StrictLoader(yaml.SafeLoader):
        pass

    StrictLoader.yaml_implicit_resolvers = {
        key: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:float"]
        for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    StrictLoader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"""^(?:[-+]?[0-9][0-9_]*(?:\.[0-9_]*(?:[eE][-+]?[0-9]+)?|[eE][-+]?[0-9]+)
            |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
            |[-+]?\.(?:inf|Inf|INF)
            |\.(?:nan|NaN|NAN))$""", re.X),
        list("-+0123456789."))
    return StrictLoader


def load_yaml(text: str) -> Any:
    """A YAML document read with :func:`strict_loader` (JSON is YAML too).

    Raises
    ------
    yaml.YAMLError
        If the text is not YAML.
    """
    import yaml

    return yaml.load(text, Loader=strict_loader())


def read_document(path: str, what: str) -> Any:
    """The YAML or JSON document of a file (:func:`load_yaml`); ``what`` names it in errors.

    Raises
    ------
    ParameterError
        ``"<what> <path>: <reason>"``: unreadable, not UTF-8, not YAML or JSON (with the line).
    """
    import yaml

    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except UnicodeDecodeError:
        raise ParameterError(f"{what} {path}: not UTF-8 text") from None
    except OSError as error:
        raise ParameterError(f"{what} {path}: {error.strerror or error}") from None
    try:
        return load_yaml(text)
    except yaml.YAMLError as error:
        where = getattr(error, "problem_mark", None)
        line = f" (line {where.line + 1})" if where is not None else ""
        raise ParameterError(f"{what} {path}: not YAML or JSON{line}") from None


def read_scenario_document(path: str | os.PathLike) -> dict:
    """The mapping of a scenario file (``launch:`` included), read by :func:`read_document`.

    Raises
    ------
    ParameterError
        Naming the file: unreadable, not UTF-8, not YAML/JSON, or not a mapping.
    """
    document = read_document(str(path), "scenario file")
    if document is None:
        return {}
    if not isinstance(document, dict):
        raise ParameterError(f"scenario file {path}: must be a mapping of scenario keys")
    return document


def _tether(key: str, description: str, unit: str, low: float, high: float, low_open: bool = False,
            **extra: Any) -> Setting:
    return Setting(f"tether.{key}", float, description, unit, low, high, low_open, **extra)


#: Physical parameters of the tether system (the paper's Sec. III and Appendix give the defaults).
TETHER: tuple[Setting, ...] = (
    _tether("orbit_radius_m", "radius R0 of B's circular equatorial orbit", "m", 6.5e6, 5.0e7),
    _tether("tether_length_m", "unstretched tether length L", "m", 1.0, 1.0e5),
    _tether("tether_radius_m", "radius of the tether's circular cross section", "m", 1.0e-5, 0.05),
    _tether("youngs_modulus_pa", "Young's modulus E of the tether, Eq. (2)", "Pa", 1.0e6, 1.0e12),
    _tether("resistivity_ohm_m", "resistivity of the conductor", "ohm m", 1.0e-10, 1.0e-3),
    _tether("yield_strength_pa", "stress at which the tether yields (the model's tension limit)", "Pa",
            1.0e3, 1.0e10),
    _tether("subsatellite_mass_kg", "mass m_A of subsatellite A", "kg", 0.0, 1.0e5, low_open=True),
    _tether("gm_m3_s2", "Earth's gravitational parameter GM", "m^3/s^2", 1.0e10, 1.0e18),
    _tether("field_surface_tesla", "dipole field on the magnetic equator at the reference radius", "T",
            1.0e-7, 1.0e-2),
    _tether("field_reference_radius_m", "radius at which field_surface_tesla holds", "m", 1.0e6, 1.0e8),
    _tether("min_current_a", "below this |I| the model reports zero current (no authority)", "A", 0.0, 1.0),
    _tether("max_current_a", "largest |I| the plasma contactor can collect: the laws never command a "
            "resistance that drives more (Res >= |EMF| / I_max)", "A", 0.0, 1.0e3, low_open=True, off=0.0,
            off_meaning="no limit"),
    Setting("tether.include_quadratic_emf", bool, "keep the (1/2) w |p_AB|^2 term of the EMF, Eq. (14)"),
)

#: Limits of the potentiometer (actuator: potentiometer).
POTENTIOMETER: tuple[Setting, ...] = (
    Setting("potentiometer.min_ohm", float, "lowest resistance of the potentiometer", "ohm", 0.0, 1.0e5),
    Setting("potentiometer.max_ohm", float, "highest resistance of the potentiometer (> min_ohm)", "ohm",
            1.0e-3, 1.0e6),
    Setting("potentiometer.rate_limit_ohm_s", float, "largest slew rate of the wiper", "ohm/s",
            1.0e-6, 1.0e9),
    Setting("potentiometer.time_constant_s", float, "first-order lag time constant (0: none)", "s",
            0.0, 1.0e6),
    Setting("potentiometer.quantization_ohm", float, "step of the reported resistance (0: none)", "ohm",
            0.0, 1.0e3),
)

#: Every scenario key but the nested ones (see :data:`SCENARIO`).
RUN: tuple[Setting, ...] = (
    Setting("controller", str, "control law: linear (Sec. IV), fl (Sec. V), hybrid (FL, then linear) or "
            "scheduled (a chain of linear laws along the equilibrium family)",
            choices=("linear", "fl", "hybrid", "scheduled")),
    Setting("from_res_u_ohm", float, "Res_u of the start equilibrium", "ohm", 0.0, 1.0e5),
    Setting("to_res_u_ohm", float, "Res_u of the target equilibrium", "ohm", 0.0, 1.0e5),
    Setting("quadrant", int, "quadrant of the start equilibrium", choices=(3, 4)),
    Setting("to_quadrant", int, "quadrant of the target (null: the start's)", choices=(3, 4), nullable=True),
    Setting("maneuver_time_s", float, "duration of the reference x_Ad(t)", "s", 1.0e-3, 1.0e9),
    Setting("duration_s", float, "simulated time of the run", "s", 1.0e-3, 1.0e9),
    Setting("initial_offset_m", list, "offset (dx, dy) of A from the start equilibrium", "m", -1.0e6, 1.0e6,
            length=2),
    Setting("initial_velocity_m_s", list, "rate offset (dx_dot, dy_dot) of A at t = 0 (the start "
            "equilibrium is at rest)", "m/s", -100.0, 100.0, length=2),
    Setting("poles_per_s", list, "closed-loop poles of the linear law (distinct)", "1/s", -10.0, 0.0,
            high_open=True, length=4),
    Setting("linear_gain", str, "gain of every linear law (linear, hybrid, scheduled): poles = placed at "
            "poles_per_s (the paper's), designed = LQR of docs/control.md", choices=("poles", "designed")),
    Setting("k1_per_s", float, "K1 of Eq. (32)", "1/s", 0.0, 1.0e3, low_open=True),
    Setting("k2_per_s2", float, "K2 of Eq. (32)", "1/s^2", 0.0, 1.0e3, low_open=True),
    Setting("implicit_fl", bool, "solve Eq. (33) exactly (else: the previous step's alpha and R_t)"),
    Setting("switch_radius_m", float, "hybrid: radius of the switching ball", "m", 0.0, 1.0e7, low_open=True),
    Setting("schedule_margin", float, "scheduled: the law switches to the next stage inside this fraction "
            "of the ball its attraction probe verified", "", 0.0, 1.0, low_open=True),
    Setting("actuator", str, "ideal: range [0, inf), no lag, rate limit or quantization (the paper); "
            "potentiometer: the potentiometer.* limits", choices=("ideal", "potentiometer")),
    Setting("control_period_s", float, "sim time between control steps (the zero-order hold)", "s",
            1.0e-3, 1.0e5),
    Setting("substep_s", float, "RK4 substep inside a control period", "s", 1.0e-3, 1.0e5),
    Setting("divergence_error_m", float, "the run has diverged when A is farther than this beyond its "
            "initial distance from the target", "m", 1.0e-3, 1.0e9),
    Setting("convergence_x_tolerance_m", float, "converged: |x - x*| at the end within this", "m",
            1.0e-6, 1.0e9),
    Setting("convergence_y_bound_m", float, "converged: |y - y*| after the maneuver within this", "m",
            1.0e-6, 1.0e9),
)

#: Every scenario key, dotted, in the order of the scenario file.
SCENARIO: dict[str, Setting] = {s.key: s for s in RUN + POTENTIOMETER + TETHER}
#: The scenario keys that are mappings of nested keys.
NESTED = ("potentiometer", "tether")


def setting(key: str) -> Setting:
    """The setting of a dotted scenario key.

    Raises
    ------
    ParameterError
        ``unknown scenario key '<key>'``.
    """
    try:
        return SCENARIO[key]
    except KeyError:
        raise ParameterError(f"unknown scenario key {key!r}") from None


def flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings -> dotted keys (``{"tether": {"a": 1}}`` -> ``{"tether.a": 1}``).

    Raises
    ------
    ParameterError
        For a key that is not a string, is empty or has an empty dotted part, and for one
        given twice (``tether.a`` and ``tether: {a: ...}``), naming it.
    """
    flat: dict[str, Any] = {}
    for key, value in values.items():
        if not isinstance(key, str):
            raise ParameterError(f"key {prefix}{key!r} must be a string")
        name = f"{prefix}{key}"
        if "" in key.split("."):
            raise ParameterError(f"{name or '(empty key)'}: a key and each of its dotted parts must not be "
                                 "empty")
        items = flatten(value, f"{name}.") if isinstance(value, Mapping) else {name: value}
        for dotted, leaf in items.items():
            if dotted in flat:
                raise ParameterError(f"{dotted}: given twice (as a dotted key and inside a mapping)")
            flat[dotted] = leaf
    return flat


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted keys -> nested mappings (the scenario file's layout).

    Raises
    ------
    ParameterError
        If a key is both a value and the parent of others (``duration_s`` and
        ``duration_s.x``), naming it.
    """
    nested: dict[str, Any] = {}
    for name, value in flat.items():
        *parents, leaf = name.split(".")
        level = nested
        for depth, parent in enumerate(parents):
            level = level.setdefault(parent, {})
            if not isinstance(level, dict):
                parent_key = ".".join(parents[:depth + 1])
                raise ParameterError(f"{parent_key}: given both as a value and as a mapping (with {name})")
        if isinstance(level.get(leaf), dict):
            raise ParameterError(f"{name}: given both as a value and as a mapping")
        level[leaf] = value
    return nested


def validate_scenario_values(values: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """Nested scenario values checked key by key; returns them flat (dotted) and canonical.

    A mapping where a value belongs, a value where a mapping belongs, an unknown key and a
    wrong type are errors naming the dotted key (prefixed by ``where``).
    """
    flat: dict[str, Any] = {}
    for key, value in values.items():
        if key in NESTED:
            if not isinstance(value, Mapping):
                raise ParameterError(f"{where}{key} must be a mapping of {key}.* keys, got {_shown(value)}")
            for nested_key, nested_value in flatten(value, f"{key}.").items():
                flat[nested_key] = _checked(nested_key, nested_value, where)
        else:
            if isinstance(value, Mapping):
                raise ParameterError(f"{where}{key} = {dict(value)!r}: a mapping where a value belongs")
            flat[key] = _checked(key, value, where)
    return flat


def _checked(key: str, value: Any, where: str) -> Any:
    if key not in SCENARIO:
        parts = key.split(".")
        for end in range(len(parts) - 1, 0, -1):
            prefix = ".".join(parts[:end])
            if prefix in SCENARIO:
                raise ParameterError(f"{where}{prefix} = {{{'.'.join(parts[end:])}: ...}}: a mapping where a "
                                     "value belongs")
        raise ParameterError(f"{where}{key}: unknown scenario key")
    return SCENARIO[key].validate(value, f"{where}{key}")


def table_markdown(settings: Iterable[Setting], defaults: Mapping[str, Any]) -> str:
    """A Markdown table of settings: key, default, allowed, meaning (the docs' tables)."""
    rows = ["| key | default | allowed | meaning |", "|---|---|---|---|"]
    for s in settings:
        default = defaults.get(s.key)
        shown = "null" if default is None else "true" if default is True else "false" if default is False \
            else repr(list(default) if isinstance(default, tuple) else default)
        rows.append(f"| `{s.key}` | `{shown}` | {s.allowed()} | {s.description.replace('|', '/')} |")
    return "\n".join(rows)
