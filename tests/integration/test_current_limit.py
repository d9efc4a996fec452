"""tether.max_current_a: a limit above a run's natural peak changes nothing; the bound holds at
every control step of a run that needs more."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from edt_tether.model import kernels
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate

MANEUVERS = {
    "fl": Scenario(),
    "hybrid": Scenario(controller="hybrid"),
    "linear designed": Scenario(
        controller="linear", from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=4, linear_gain="designed"
    ),
    "scheduled": Scenario(
        controller="scheduled", linear_gain="designed", to_res_u_ohm=120.0, duration_s=60000.0
    ),
}


def _limited(scenario: Scenario, limit_a: float) -> Scenario:
    return dataclasses.replace(scenario, tether=scenario.tether.with_changes(max_current_a=limit_a))


def _currents(result) -> np.ndarray:
    c = result.setup.model.constants
    return np.array(
        [
            abs(kernels.emf_v(c, x, y)) / (applied + c.res_i_ohm)
            for (x, _, y, _), applied in zip(result.states, result.res_u_applied_ohm, strict=True)
        ]
    )


@pytest.mark.parametrize("name", list(MANEUVERS))
def test_a_limit_above_the_natural_peak_is_the_unlimited_run(name: str) -> None:
    free = simulate(MANEUVERS[name])
    peak = free.summary()["current_max_abs_a"]
    limited = simulate(_limited(MANEUVERS[name], peak * 1.0001))
    assert limited.states == free.states
    assert limited.res_u_commanded_ohm == free.res_u_commanded_ohm
    a, b = free.summary(), limited.summary()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b and b["current_limited_count"] == 0


@pytest.mark.parametrize("name", list(MANEUVERS))
def test_the_bound_holds_at_every_step(name: str) -> None:
    free = simulate(MANEUVERS[name])
    limit_a = 0.8 * free.summary()["current_max_abs_a"]
    limited = simulate(_limited(MANEUVERS[name], limit_a))
    summary = limited.summary()
    currents = _currents(limited)
    assert np.all(currents <= limit_a * (1.0 + 1e-12))
    assert summary["current_max_abs_a"] <= limit_a * (1.0 + 1e-12)
    assert summary["current_limited_count"] == sum(limited.current_limited) > 0
    # where the limit acted, the command sits on the floor |EMF| / I_max - Res_i
    c = limited.setup.model.constants
    for (x, _, y, _), commanded, flag in zip(
        limited.states, limited.res_u_commanded_ohm, limited.current_limited, strict=True
    ):
        if flag:
            assert commanded == pytest.approx(kernels.current_floor_res_u_ohm(c, x, y, limit_a), rel=1e-12)
