"""Parameter mapping of `edt launch`: a scenario's values as node parameters, checked with the
nodes' own specs before any process starts, written as standard ROS parameter files."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from edt_tether.contract import resolve
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario
from edt_tether.tools.faults import LaunchPlan

MODES = ("lockstep", "realtime")
DEFAULT_REAL_TIME_FACTOR = 1000.0
#: Parameters every node takes besides its SPECS.
COMMON_PARAMETERS = ("use_sim_time", "autostart")


def node_parameters(scenario: Scenario, mode: str = "lockstep",
                    real_time_factor: float = DEFAULT_REAL_TIME_FACTOR) -> dict[str, dict[str, Any]]:
    """Parameter values (dotted names) of each node for ``scenario``.

    Every node parameter that is a scenario field gets the scenario's value; the plant also
    gets ``mode`` and ``real_time_factor``.
    """
    from edt_tether.nodes import actuator_node, controller_node, plant_node
    from edt_tether.nodes.params import node_values_from_scenario

    if mode not in MODES:
        raise ParameterError(f"mode = {mode!r} must be one of {', '.join(MODES)}")
    values = scenario.to_dict()
    parameters = {module.NODE_NAME: node_values_from_scenario(values, module.SPECS)
                  for module in (plant_node, controller_node, actuator_node)}
    parameters["plant_node"].update(mode=mode, real_time_factor=float(real_time_factor))
    return parameters


def check_node_values(parameters: Mapping[str, Mapping[str, Any]], where: str = "launch.parameters") -> None:
    """Refuse, before anything starts, a value a node would refuse (one definition: the node's
    specs, i.e. settings.py), an unknown parameter or an impossible combination.

    Raises
    ------
    ParameterError
        ``launch.parameters.<node>.<name> = ...: must be ...`` (one line, naming the key).
    """
    from edt_tether.nodes import actuator_node, controller_node, plant_node
    from edt_tether.nodes.params import scenario_from_values

    for module in (plant_node, controller_node, actuator_node):
        values = parameters.get(module.NODE_NAME, {})
        specs = {spec.name: spec for spec in module.SPECS}
        for name, value in values.items():
            key = f"{where}.{module.NODE_NAME}.{name}"
            if name in COMMON_PARAMETERS:
                continue
            spec = specs.get(name)
            if spec is None:
                raise ParameterError(f"{key}: {module.NODE_NAME} has no parameter {name!r}")
            reason = spec.check(value)
            if reason is not None:
                raise ParameterError(f"{where}.{module.NODE_NAME}: {reason}")
        try:
            scenario_from_values({n: v for n, v in values.items() if n in specs}, module.SCENARIO_FIELDS)
        except (ParameterError, TypeError, ValueError) as error:
            raise ParameterError(f"{where}.{module.NODE_NAME}: {error}") from None


def check_faults(plan: LaunchPlan, scenario: Scenario) -> None:
    """Refuse a scheduled kill that can never fire (after the run's end)."""
    for fault in plan.kills:
        if fault.at_s > scenario.duration_s:
            raise ParameterError(f"kill {fault.node}: at_s = {fault.at_s:g} s is after the run's end "
                                 f"(duration_s = {scenario.duration_s:g} s): it would never fire")


def write_params_files(parameters: Mapping[str, Mapping[str, Any]], directory: str | os.PathLike,
                       namespace: str = "/") -> dict[str, Path]:
    """One ``<node>.params.yaml`` per node (standard ``node: ros__parameters:`` layout), keyed by
    the node's fully qualified name in ``namespace`` (``/tether_b/plant_node``)."""
    from edt_tether.nodes.params import nest

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = {}
    for node_name, values in parameters.items():
        path = directory / f"{node_name}.params.yaml"
        key = resolve(node_name, namespace)
        path.write_text(yaml.safe_dump({key: {"ros__parameters": nest(values)}}, sort_keys=False),
                        encoding="utf-8")
        paths[node_name] = path
    return paths
