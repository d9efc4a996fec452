"""Shared closed-loop runs of the integration tests (each run costs about a second)."""

from __future__ import annotations

import pytest
from edt_tether.scenario import Scenario
from edt_tether.simulation import SimulationResult, simulate


class RunCache:
    """simulate(scenario) at most once per session for each distinct scenario."""

    def __init__(self) -> None:
        self._runs: dict[Scenario, SimulationResult] = {}

    def get(self, scenario: Scenario) -> SimulationResult:
        if scenario not in self._runs:
            self._runs[scenario] = simulate(scenario)
        return self._runs[scenario]


@pytest.fixture(scope="session")
def runs() -> RunCache:
    return RunCache()
