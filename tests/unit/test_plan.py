"""The run plan (edt_tether.plan): solved once by the launcher, read back to the same doubles."""

from __future__ import annotations

import json
import math

import pytest
from edt_tether.model.errors import ParameterError
from edt_tether.plan import read_plan, write_plan
from edt_tether.scenario import Scenario, build


def test_plan_reads_back_the_launchers_equilibria_bit_for_bit(tmp_path) -> None:
    scenario = Scenario()
    setup = build(scenario)
    plan = read_plan(write_plan(setup, tmp_path / "plan.json"), scenario)
    assert plan.start == setup.start and plan.target == setup.target
    assert plan.schedule is None
    assert plan.equilibria() == {(10.0, 3): setup.start, (50.0, 3): setup.target}


def test_plan_holds_the_scheduled_laws_stages(tmp_path) -> None:
    scenario = Scenario(controller="scheduled", linear_gain="designed")
    setup = build(scenario)
    plan = read_plan(write_plan(setup, tmp_path / "plan.json"), scenario)
    expected = setup.controller.stages
    assert len(plan.schedule) == len(expected) >= 1
    for got, want in zip(plan.schedule, expected, strict=True):
        assert got.equilibrium == want.equilibrium and got.gain == tuple(want.gain)
        for index in range(2, 6):  # entry ball: NaN / -inf for the first stage
            assert (got[index] == want[index]) or (math.isnan(got[index]) and math.isnan(want[index]))


@pytest.mark.parametrize(("other", "words"), [
    (Scenario(from_res_u_ohm=12.0), "was made for from_res_u_ohm = 10.0, the node has 12.0"),
    (Scenario(controller="linear"), "was made for controller = 'fl', the node has 'linear'"),
])
def test_a_plan_of_another_scenario_is_refused_naming_the_key(tmp_path, other: Scenario, words: str) -> None:
    path = write_plan(build(Scenario()), tmp_path / "plan.json")
    with pytest.raises(ParameterError, match=words):
        read_plan(path, other)


def test_a_malformed_plan_is_refused_in_one_line(tmp_path) -> None:
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"version": 99}), encoding="utf-8")
    with pytest.raises(ParameterError, match=r"run_plan = .*: not a run plan .*version 99"):
        read_plan(path, Scenario())
    with pytest.raises(ParameterError, match="not a run plan"):
        read_plan(tmp_path / "missing.json", Scenario())
