"""The run plan: what a run solves once, handed to every process of the run (ROS-free).

``edt launch`` builds the run (:func:`edt_tether.scenario.build`: the start and target
equilibria, the gains, the scheduled law's schedule) and writes it as JSON (:func:`write_plan`)
beside the nodes' parameter files; the plant and the controller get its path as their
``run_plan`` parameter and take the equilibria (and the schedule) from it at configure instead
of solving them again. A node started by hand (``run_plan`` empty) computes them itself.

Floats are written with ``repr`` (JSON's default), which reads back to the same double: the
plan changes nothing in the trajectory, lockstep stays equal to the offline run bit for bit.

A plan belongs to one scenario: a node refuses one whose ``scenario`` disagrees with its own
parameters on a key the plan depends on (:data:`PLAN_KEYS`), naming the key.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

from edt_tether.model.equilibria import Equilibrium
from edt_tether.model.errors import ParameterError

PLAN_VERSION = 1
#: Scenario keys the plan's contents depend on (a node compares its own values with them).
PLAN_KEYS = ("from_res_u_ohm", "to_res_u_ohm", "quadrant", "to_quadrant", "controller", "linear_gain",
             "poles_per_s", "schedule_margin", "tether")
_EQUILIBRIUM_FIELDS = tuple(f.name for f in fields(Equilibrium) if f.name != "params")


def _equilibrium_dict(eq: Equilibrium) -> dict[str, Any]:
    return {name: getattr(eq, name) for name in _EQUILIBRIUM_FIELDS}


def _equilibrium(values: Mapping[str, Any], tether: Any) -> Equilibrium:
    return Equilibrium(**{name: values[name] for name in _EQUILIBRIUM_FIELDS}, params=tether)


def plan_dict(setup: Any) -> dict[str, Any]:
    """The plan of a :class:`~edt_tether.scenario.ScenarioSetup`."""
    stages = getattr(setup.controller, "stages", None)
    return {
        "version": PLAN_VERSION,
        "scenario": setup.scenario.to_dict(),
        "start": _equilibrium_dict(setup.start),
        "target": _equilibrium_dict(setup.target),
        "schedule": None if stages is None else [
            {"equilibrium": _equilibrium_dict(stage.equilibrium), "gain": list(stage.gain),
             "entry_x_m": stage.entry_x_m, "entry_y_m": stage.entry_y_m,
             "entry_radius_m": stage.entry_radius_m, "verified_radius_m": stage.verified_radius_m}
            for stage in stages],
    }


def write_plan(setup: Any, path: str | os.PathLike) -> Path:
    """The plan of ``setup`` as JSON at ``path``."""
    path = Path(path)
    # allow_nan: a schedule's first stage has no entry ball (NaN centre, -inf radius)
    path.write_text(json.dumps(plan_dict(setup), indent=1, allow_nan=True), encoding="utf-8")
    return path


class RunPlan:
    """A plan read back: its equilibria by (Res_u, quadrant) and its schedule, if any."""

    def __init__(self, document: Mapping[str, Any], scenario: Any) -> None:
        tether = scenario.tether
        self.scenario_values: dict[str, Any] = dict(document["scenario"])
        self.start = _equilibrium(document["start"], tether)
        self.target = _equilibrium(document["target"], tether)
        self.schedule = None
        if document.get("schedule") is not None:
            from edt_tether.control.scheduled import Stage

            self.schedule = tuple(
                Stage(_equilibrium(stage["equilibrium"], tether), tuple(float(k) for k in stage["gain"]),
                      float(stage["entry_x_m"]), float(stage["entry_y_m"]), float(stage["entry_radius_m"]),
                      float(stage["verified_radius_m"]))
                for stage in document["schedule"])

    def equilibria(self) -> dict[tuple[float, int], Equilibrium]:
        """(Res_u, quadrant) -> equilibrium of every equilibrium the plan holds."""
        found = {(eq.res_u_ohm, eq.quadrant): eq for eq in (self.start, self.target)}
        for stage in self.schedule or ():
            found.setdefault((stage.equilibrium.res_u_ohm, stage.equilibrium.quadrant), stage.equilibrium)
        return found


def read_plan(path: str | os.PathLike, scenario: Any, keys: tuple[str, ...] = PLAN_KEYS) -> RunPlan:
    """The plan at ``path`` for a node whose parameters make ``scenario`` (the node's own
    ``keys`` of :data:`PLAN_KEYS` are compared).

    Raises
    ------
    ParameterError
        ``run_plan = PATH: ...`` for an unreadable or malformed file, another version, or a
        plan made for other values of a :data:`PLAN_KEYS` key (named).
    """
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
        if document.get("version") != PLAN_VERSION:
            raise ValueError(f"version {document.get('version')!r}, expected {PLAN_VERSION}")
        plan = RunPlan(document, scenario)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
        raise ParameterError(f"run_plan = {str(path)!r}: not a run plan ({type(error).__name__}: {error})"
                             ) from None
    own = scenario.to_dict()
    for key in keys:
        if not _same(plan.scenario_values.get(key), own.get(key)):
            raise ParameterError(f"run_plan = {str(path)!r} was made for {key} = "
                                 f"{plan.scenario_values.get(key)!r}, the node has {own.get(key)!r}")
    return plan


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b
