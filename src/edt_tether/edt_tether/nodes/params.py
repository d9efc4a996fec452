"""ROS parameters of the three nodes: specs, descriptors, validation, and the scenario mapping.

Every tunable of a node is a :class:`ParamSpec`. Its default comes from the node's YAML file
in the package's ``config/`` (standard ``node_name: ros__parameters:`` layout); nested keys
become dotted names (``tether.orbit_radius_m``). A parameter that is also a
:class:`~edt_tether.scenario.Scenario` field has the field's name, so a scenario maps onto
node parameters by name (:func:`node_values_from_scenario`) and back
(:func:`scenario_from_values`); the core then validates the combination.

Validation happens in three layers, at start-up and on ``set_parameters`` alike:

1. rclpy applies the descriptor: type, ``read_only``, integer / floating-point range;
2. :meth:`ParamSpec.check`: string choices, array length, finite array elements;
3. the node's own check, which builds the core objects (``Scenario``, ``TetherParameters``,
   ``PotentiometerConfig``, equilibria, gains) and reports their :class:`ParameterError`.

A rejected update returns ``SetParametersResult(successful=False, reason=...)`` naming the
parameter and what is allowed; a rejected start-up value raises :class:`ConfigError`, which
``main()`` turns into one line on stderr and exit status 2.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

import yaml
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from edt_tether.model.errors import ParameterError
from edt_tether.settings import TETHER, Setting, nest
from edt_tether.settings import flatten as _flatten

_TYPES = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
    list: ParameterType.PARAMETER_DOUBLE_ARRAY,
}


class ConfigError(Exception):
    """A node cannot start with its parameters; the message is the one line to print."""


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter: its :class:`~edt_tether.settings.Setting` (type, range, meaning) and
    whether it is read-only.

    A parameter that is a scenario key has the key's setting (:meth:`of`); a node's own
    parameter defines its setting here: ``kind`` is ``float``, ``int``, ``bool``, ``str`` or
    ``list`` (a double array of ``length`` elements, each in [low, high]).
    """

    name: str
    kind: type
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[Any, ...] = ()
    length: int | None = None
    read_only: bool = False
    setting: Setting | None = None

    @classmethod
    def of(cls, setting: Setting, read_only: bool = False, name: str | None = None) -> ParamSpec:
        """The parameter of a scenario key (named by the key unless ``name`` is given)."""
        return cls(name or setting.key, setting.kind, setting.description, setting.unit, setting.low,
                   setting.high, setting.choices, setting.length, read_only, setting)

    @property
    def definition(self) -> Setting:
        """The setting that defines the allowed values."""
        if self.setting is not None:
            return self.setting
        return Setting(self.name, self.kind, self.description, self.unit, self.low, self.high,
                       choices=self.choices, length=self.length)

    def allowed(self) -> str:
        """What values are allowed, as a phrase (also the descriptor's constraints)."""
        if self.setting is not None and self.setting.nullable:
            return f"0 (the same as quadrant) or {self.setting.allowed().removeprefix('null or ')}"
        return self.definition.allowed()

    def descriptor(self) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(
            name=self.name, type=_TYPES[self.kind], read_only=self.read_only,
            description=self.description + (f" [{self.unit}]" if self.unit else ""),
            additional_constraints=self.allowed())
        low, high = self.low, self.high
        if self.choices and self.kind is int:
            low, high = min(self.choices), max(self.choices)
            if self.setting is not None and self.setting.nullable:
                low = 0
        if self.kind is float and low is not None:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
        elif self.kind is int and low is not None:
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
        return descriptor

    def check(self, value: Any) -> str | None:
        """The reason ``value`` is not allowed (what rclpy's descriptor does not check), or None."""
        if self.setting is not None and self.setting.nullable and value == 0:
            return None
        try:
            self.definition.validate(list(value) if self.kind is list else value, self.name)
        except ParameterError as error:
            return str(error)
        return None

    def coerce(self, value: Any) -> Any:
        """``value`` (from a scenario) as the ROS parameter type: int -> float, None -> 0, tuple -> list."""
        if self.kind is list:
            return [float(v) for v in value]
        if self.kind is float:
            return float(value)
        if self.kind is int:
            return 0 if value is None else int(value)
        return value


#: The tether's physical parameters, read-only: the model and equilibria are built from them.
TETHER_SPECS: tuple[ParamSpec, ...] = tuple(ParamSpec.of(setting, read_only=True) for setting in TETHER)


#: Every node's /diagnostics heartbeat interval.
DIAGNOSTICS_SPEC = ParamSpec("diagnostics_period_s", float, "wall time between /diagnostics heartbeats "
                             "(changes go out as soon as the node is idle, errors at once)", "s",
                             0.05, 3600.0)
OBSERVER_COUNT_SPEC = ParamSpec("observer_count", int, "readers besides the loop's own (edt launch's "
                                "observer, recorders) that the node's loop writer must have matched "
                                "before its first sample (the plant: on every loop topic)", low=0,
                                high=64, read_only=True)
RUN_PLAN_SPEC = ParamSpec("run_plan", str, "JSON run plan of edt launch (edt_tether.plan: equilibria, "
                          "schedule solved once per run); empty: the node solves them itself",
                          read_only=True)
JOIN_SETTLE_SPEC = ParamSpec("join_settle_s", float, "wall time the node holds its first loop samples, "
                             "then answers only the newest valid one (a respawn receives up to 1000 "
                             "old samples at once; 0: off)", "s", 0.0, 10.0, read_only=True)


def default_config_text(node_name: str) -> str:
    """The text of ``config/<node>.yaml`` (package data) for ``node_name`` (``plant_node`` ...)."""
    filename = node_name.removesuffix("_node") + ".yaml"
    return resources.files("edt_tether").joinpath("config", filename).read_text(encoding="utf-8")


def load_defaults(node_name: str) -> dict[str, Any]:
    """The node's default parameters (dotted names) from its package YAML file."""
    document = yaml.safe_load(default_config_text(node_name)) or {}
    try:
        return _flatten(document[node_name]["ros__parameters"])
    except (KeyError, TypeError):
        raise ConfigError(f"{node_name}: config file lacks '{node_name}: ros__parameters:'") from None


#: Parameters rclpy declares itself, whose package defaults reach it only as overrides.
ROS_DECLARED = ("use_sim_time",)


def wildcard_defaults_text(node_name: str) -> str | None:
    """The parameters rclpy declares itself (``use_sim_time``) from the package defaults of the
    executable ``node_name``, as a parameter file for any node name (``/**:``), so that a
    renamed node still gets them.

    Only those: the node's own parameters are declared with the package defaults as their
    default values (:class:`~edt_tether.nodes.params.NodeParameters`). Passing every default as
    a file hid a wrong type: rcl merges a ``-p to_res_u_ohm:=fifty`` with the file's
    ``to_res_u_ohm: 50.0`` of the same key and kept the double, so the string was silently
    ignored instead of refused (measured; the refusal is now one line, exit 2).
    """
    defaults = load_defaults(node_name)
    own = {key: defaults[key] for key in ROS_DECLARED if key in defaults}
    if not own:  # rcl refuses an empty ros__parameters mapping
        return None
    lines = ['"/**":', "  ros__parameters:"]
    lines += [f"    {key}: {'true' if value is True else 'false' if value is False else value}"
              for key, value in own.items()]
    return "\n".join(lines) + "\n"


def node_values_from_scenario(scenario_dict: Mapping[str, Any], specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Parameter values (dotted names, ROS types) of the specs that are scenario fields."""
    flat = _flatten(scenario_dict)
    return {spec.name: spec.coerce(flat[spec.name]) for spec in specs if spec.name in flat}


def named_equilibrium(name: str, res_u_ohm: float, quadrant: int, tether: Any):
    """The equilibrium of ``res_u_ohm`` in ``quadrant``; a failure names the parameter ``name``.

    Raises
    ------
    ParameterError
        ``"<name> = <value> ohm has no relative equilibrium in quadrant <q>"`` (the words of
        :func:`edt_tether.scenario.build`).
    """
    from edt_tether.model.equilibria import equilibrium_in_quadrant
    from edt_tether.model.errors import ParameterError

    try:
        return equilibrium_in_quadrant(res_u_ohm, quadrant, tether)
    except ParameterError:
        raise ParameterError(f"{name} = {res_u_ohm:g} ohm has no relative equilibrium in quadrant "
                             f"{quadrant}") from None


def scenario_from_values(values: Mapping[str, Any], scenario_fields: Iterable[str]):
    """The :class:`Scenario` whose fields ``scenario_fields`` come from parameter ``values``.

    Raises
    ------
    ParameterError
        From the core, naming the field, if the combination is not valid.
    """
    from edt_tether.scenario import Scenario

    nested = nest(values)
    chosen = {name: nested[name] for name in scenario_fields if name in nested}
    if chosen.get("to_quadrant") == 0:
        chosen["to_quadrant"] = None
    return Scenario.from_dict(chosen)


class NodeParameters:
    """Declares a node's specs with descriptors and YAML defaults, and guards updates.

    ``check(changes, values)`` is the node's own validation: it gets the changed values and
    the complete set after the change (dotted names) and returns a reason or None.
    ``apply(changes, values)`` runs once an update has been accepted.

    With ``ready`` (a managed node: true once configured), the declaration checks only each
    value's type and range; the node's own check runs in :meth:`validate_all` (its configure
    transition) and on updates once ``ready()`` holds, and ``apply`` only then.
    """

    def __init__(self, node: Node, specs: Sequence[ParamSpec],
                 check: Callable[[dict[str, Any], dict[str, Any]], str | None],
                 apply: Callable[[dict[str, Any], dict[str, Any]], None],
                 ready: Callable[[], bool] | None = None) -> None:
        self._node = node
        self._specs = {spec.name: spec for spec in specs}
        self._check = check
        self._apply = apply
        self._ready = ready
        self._pending: tuple[dict[str, Any], dict[str, Any]] | None = None
        # The defaults belong to the executable, not to the runtime name (``-r __node:=``).
        self.values = self._declare(getattr(node, "executable_name", node.get_name()), specs)
        if ready is None:
            self.validate_all()
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_post_set)

    def validate_all(self) -> None:
        """Check the current values together (the node's check too); ConfigError names the key."""
        reason = self._validate(self.values, self.values, own_check=True)
        if reason is not None:
            raise ConfigError(f"{self._node.get_name()}: invalid parameters: {reason}")

    def _declare(self, node_name: str, specs: Sequence[ParamSpec]) -> dict[str, Any]:
        defaults = load_defaults(node_name)
        values: dict[str, Any] = {}
        for spec in specs:
            if spec.name not in defaults:
                raise ConfigError(f"{node_name}: config/{node_name.removesuffix('_node')}.yaml has no "
                                  f"default for '{spec.name}'")
            try:
                value = self._node.declare_parameter(spec.name, spec.coerce(defaults[spec.name]),
                                                     spec.descriptor()).value
            except (InvalidParameterValueException, InvalidParameterTypeException) as error:
                raise ConfigError(f"{node_name}: invalid parameter at start-up: "
                                  f"{_reason(error, spec)}") from None
            values[spec.name] = list(value) if spec.kind is list else value
        return values

    def _validate(self, changes: dict[str, Any], values: dict[str, Any], own_check: bool = False
                  ) -> str | None:
        for name, value in changes.items():
            spec = self._specs.get(name)
            reason = spec.check(value) if spec is not None else None
            if reason is not None:
                return reason
        if not own_check and self._ready is not None and not self._ready():
            return None  # checked together at configure
        try:
            reason = self._check(changes, values)
        except Exception as error:  # noqa: BLE001 - a validator bug must reject, not kill the node
            return f"{type(error).__name__}: {error}"
        return None if reason is None else self._parameter_named(reason)

    def _parameter_named(self, reason: str) -> str:
        """The core names a nested field by its leaf (``max_ohm = ...``): use the parameter's name."""
        leaf = reason.split(" ", 1)[0]
        names = [name for name in self._specs if name.endswith("." + leaf)]
        return names[0] + reason[len(leaf):] if len(names) == 1 else reason

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = {p.name: (list(p.value) if isinstance(p.value, Sequence) and not isinstance(p.value, str)
                            else p.value)
                   for p in parameters if p.name in self._specs}
        if not changes:
            return SetParametersResult(successful=True)
        values = {**self.values, **changes}
        reason = self._validate(changes, values)
        if reason is not None:
            self._node.get_logger().warning(f"rejected parameter update: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        self._pending = (changes, values)
        return SetParametersResult(successful=True)

    def _on_post_set(self, parameters: list[Parameter]) -> None:
        if self._pending is None:
            return
        changes, values = self._pending
        self._pending = None
        self.values = values
        if self._ready is None or self._ready():
            self._apply(changes, values)


def _reason(error: Exception, spec: ParamSpec) -> str:
    """rclpy's descriptor refusal as ``"<name> = <value> must be <allowed>"``."""
    text = str(error)
    value = re.search(r"value \((.*)\) for parameter|to '(.*)' of type", text)
    shown = next((group for group in value.groups() if group is not None), "?") if value else "?"
    kind = "" if isinstance(error, InvalidParameterValueException) else f" of type {spec.kind.__name__}"
    return f"{spec.name} = {shown} must be {spec.allowed()}{kind}"


def parameters_markdown(node_name: str, specs: Iterable[ParamSpec]) -> str:
    """The Markdown table of a node's parameters (docs/ros.md): name, default, allowed, meaning."""
    defaults = load_defaults(node_name)
    rows = ["| parameter | default | allowed | meaning |", "|---|---|---|---|"]
    for spec in specs:
        default = defaults[spec.name]
        shown = "true" if default is True else "false" if default is False else repr(default)
        meaning = (spec.description + (" (read-only)" if spec.read_only else "")).replace("|", "\\|")
        rows.append(f"| `{spec.name}` | `{shown}` | {spec.allowed()} | {meaning} |")
    return "\n".join(rows)
