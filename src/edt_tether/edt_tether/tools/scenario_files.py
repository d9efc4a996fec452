"""Scenario files of `edt launch`: the :class:`~edt_tether.scenario.Scenario` keys and the
``launch:`` mapping (:mod:`edt_tether.tools.faults`) of one YAML file."""

from __future__ import annotations

import os

from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario
from edt_tether.settings import read_scenario_document
from edt_tether.tools.faults import LaunchPlan, plan_from_dict


def load_scenario(path: str | os.PathLike | None) -> Scenario:
    """The scenario in a YAML file of :meth:`Scenario.from_dict` keys (None: the default).

    A ``launch:`` mapping (:mod:`edt_tether.tools.faults`) is not part of the scenario and is
    ignored here; :func:`load_launch_file` reads both.

    Raises
    ------
    ParameterError
        Naming the file and the key, if the file is unreadable or a value is invalid.
    """
    return load_launch_file(path)[0]


def load_launch_file(path: str | os.PathLike | None) -> tuple[Scenario, LaunchPlan]:
    """The scenario and the ``launch:`` plan of a scenario file (None: both defaults)."""
    if path is None:
        return Scenario(), LaunchPlan()
    document = read_scenario_document(path)  # the same reader (YAML 1.2 numbers) as edt simulate's
    launch = document.pop("launch", None)
    try:
        return Scenario.from_dict(document), plan_from_dict(launch)
    except (ParameterError, TypeError, ValueError) as error:
        raise ParameterError(f"scenario file {path}: {error}") from None
