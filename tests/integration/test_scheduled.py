"""The scheduled law: its kernel's switching rule, compiled == interpreted, batch == simulate(),
and the schedule builder on small cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.control.design import designed_gain
from edt_tether.control.scheduled import (
    PROBE_DIRECTIONS,
    PROBE_RADII_M,
    ScheduledController,
    Stage,
    probe_scenarios,
    verified_radius_m,
)
from edt_tether.model import kernels
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import equilibrium_in_quadrant
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario, build
from edt_tether.simulation import simulate

from edt_tether import batch

OMEGA = Scenario().tether.orbital_rate_rad_s


@pytest.fixture(scope="module")
def chain() -> ScheduledController:
    """Stages at 10, 30 and 50 ohm (q4, designed gains); entry balls of 100 m about the previous
    stage's equilibrium."""
    eqs = [equilibrium_in_quadrant(r, 4) for r in (10.0, 30.0, 50.0)]
    stages = [Stage(eqs[0], designed_gain(eqs[0]), math.nan, math.nan, -math.inf, math.nan)]
    stages += [
        Stage(eq, designed_gain(eq), previous.x_m, previous.y_m, 100.0, 200.0)
        for previous, eq in zip(eqs, eqs[1:], strict=False)
    ]
    return ScheduledController(TetherModel(eqs[0].params), stages)


def _command(chain: ScheduledController, state: kernels.LawState, time_s: float, z):
    return kernels.law_command(chain.model.constants, chain.law, state, time_s, *z)


def _linear_res_u(stage: Stage, z) -> float:
    eq, k = stage.equilibrium, stage.gain
    delta = -(k[0] * (z[0] - eq.x_m) + k[1] * z[1] + k[2] * (z[2] - eq.y_m) + k[3] * z[3])
    return eq.res_total_ohm + delta - eq.params.inherent_resistance_ohm


def test_law_padding_and_count(chain: ScheduledController) -> None:
    law = chain.law
    assert law.law == kernels.LAW_SCHEDULED and law.stage_count == 3
    assert len(law.stages) == kernels.MAX_STAGES
    assert all(stage == law.stages[2] for stage in law.stages[3:])
    assert (law.target_x_m, law.target_y_m) == (
        chain.stages[-1].equilibrium.x_m,
        chain.stages[-1].equilibrium.y_m,
    )


def test_outside_every_entry_ball_the_first_stage_holds(chain: ScheduledController) -> None:
    first = chain.stages[0].equilibrium
    z = (first.x_m + 150.0, 0.0, first.y_m, 0.0)  # 150 m > 100 m from the centre of stage 1's ball
    out, state = _command(chain, kernels.LawState(0.0, math.pi, math.nan, 0), 0.0, z)
    assert state.stage_index == 0 and math.isnan(state.switch_time_s)
    assert out.res_u_ohm == pytest.approx(_linear_res_u(chain.stages[0], z), rel=1e-14)
    assert out.mode == 1 and out.x_ref_m == first.x_m


def test_rates_count_in_the_entry_ball(chain: ScheduledController) -> None:
    first = chain.stages[0].equilibrium
    inside = (first.x_m + 60.0, 0.0, first.y_m, 0.0)
    moving = (first.x_m + 60.0, 41.0 * OMEGA, first.y_m, 0.0)  # 60 m + 41 m > 100 m
    assert _command(chain, kernels.LawState(0.0, math.pi, math.nan, 0), 0.0, inside)[1].stage_index == 1
    assert _command(chain, kernels.LawState(0.0, math.pi, math.nan, 0), 0.0, moving)[1].stage_index == 0


def test_switching_moves_on_latches_and_times_the_last_stage(chain: ScheduledController) -> None:
    eqs = [stage.equilibrium for stage in chain.stages]
    state = kernels.LawState(0.0, math.pi, math.nan, 0)
    at_first = (eqs[0].x_m, 0.0, eqs[0].y_m, 0.0)
    out, state = _command(chain, state, 10.0, at_first)
    assert state.stage_index == 1 and math.isnan(state.switch_time_s)
    assert out.res_u_ohm == pytest.approx(_linear_res_u(chain.stages[1], at_first), rel=1e-14)
    out, state = _command(chain, state, 20.0, at_first)  # back outside stage 2's ball: stage 1 stays
    assert state.stage_index == 1
    at_second = (eqs[1].x_m + 1.0, 0.0, eqs[1].y_m, 0.0)
    out, state = _command(chain, state, 30.0, at_second)
    assert (state.stage_index, state.switch_time_s) == (2, 30.0)
    _, state = _command(chain, state, 40.0, at_first)  # far from everything: latched at the last stage
    assert (state.stage_index, state.switch_time_s) == (2, 30.0)


def test_one_step_can_pass_several_stages() -> None:
    eqs = [equilibrium_in_quadrant(r, 4) for r in (10.0, 12.0, 14.0)]
    stages = [
        Stage(eqs[0], designed_gain(eqs[0]), math.nan, math.nan, -math.inf, math.nan),
        Stage(eqs[1], designed_gain(eqs[1]), eqs[0].x_m, eqs[0].y_m, 5000.0, 5000.0),
        Stage(eqs[2], designed_gain(eqs[2]), eqs[0].x_m, eqs[0].y_m, 5000.0, 5000.0),
    ]
    law = ScheduledController(TetherModel(eqs[0].params), stages)
    out, state = kernels.law_command(
        law.model.constants, law.law, law.state, 0.0, eqs[0].x_m, 0.0, eqs[0].y_m, 0.0
    )
    assert (state.stage_index, state.switch_time_s) == (2, 0.0)


def test_compiled_scheduled_law_equals_the_interpreted_one(chain: ScheduledController) -> None:
    compiled = batch.compiled_kernels()
    rng = np.random.default_rng(3)
    c = chain.model.constants
    centre = chain.stages[1].equilibrium
    seen = set()
    for _ in range(300):
        z = (
            centre.x_m + rng.normal(0, 150.0),
            rng.normal(0, 0.1),
            centre.y_m + rng.normal(0, 150.0),
            rng.normal(0, 0.1),
        )
        state = kernels.LawState(0.0, math.pi, math.nan, int(rng.integers(0, 3)))
        expected = kernels.law_command(c, chain.law, state, 100.0, *z)
        got = compiled.law_command(c, chain.law, state, 100.0, *z)
        # NaN == NaN here (a hand-over not made yet): compare the fields as arrays
        np.testing.assert_array_equal(batch.flat_fields(got), batch.flat_fields(expected))
        seen.add(expected[1].stage_index)
    assert seen == {0, 1, 2}


def test_kernel_row_round_trip(chain: ScheduledController) -> None:
    row = np.array(batch.flat_fields(chain.law))
    assert len(row) == 19 + kernels.MAX_STAGES * kernels.STAGE_FIELDS
    np.testing.assert_array_equal(batch.flat_fields(kernels.law_from_row(row)), row)
    np.testing.assert_array_equal(batch.flat_fields(batch.compiled_kernels().law_from_row(row)), row)


SCHEDULED = [
    dict(from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=3),
    dict(from_res_u_ohm=10.0, to_res_u_ohm=300.0, quadrant=4),
    dict(
        from_res_u_ohm=50.0,
        to_res_u_ohm=10.0,
        quadrant=4,
        initial_offset_m=(40.0, -30.0),
        actuator="potentiometer",
    ),
    dict(from_res_u_ohm=10.0, to_res_u_ohm=120.0, quadrant=3, tether={"max_current_a": 5.0}),
]


@pytest.mark.parametrize("values", SCHEDULED)
def test_a_scheduled_case_equals_simulate(values: dict) -> None:
    scenario = Scenario.from_dict(
        dict(controller="scheduled", linear_gain="designed", duration_s=80000.0, **values)
    )
    offline = simulate(scenario)
    expected = offline.summary()
    (compiled,) = batch.simulate_many([scenario])
    for key in (
        "ok",
        "converged",
        "failure",
        "steps",
        "infeasible_command_count",
        "current_limited_count",
        "hybrid_switch_time_s",
    ):
        assert compiled[key] == expected[key], key
    np.testing.assert_allclose(compiled["final_state"], expected["final_state"], rtol=0, atol=1e-6)
    assert expected["converged"] and expected["final_error_m"] < 1.0
    # the chain ends in the target's law, which took over at the reported time
    assert offline.setup.controller.stage_index == len(offline.setup.controller.stages) - 1
    assert expected["res_u_commanded_min_ohm"] >= 0.0


def test_fig10_schedule_has_verified_stages_in_order() -> None:
    setup = build(
        Scenario(
            controller="scheduled",
            linear_gain="designed",
            from_res_u_ohm=10.0,
            to_res_u_ohm=300.0,
            quadrant=4,
        )
    )
    stages = setup.controller.stages
    res_u = [stage.equilibrium.res_u_ohm for stage in stages]
    assert res_u[0] == 10.0 and res_u[-1] == 300.0 and res_u == sorted(res_u)
    for previous, stage in zip(stages, stages[1:], strict=False):
        assert stage.verified_radius_m in PROBE_RADII_M
        assert stage.entry_radius_m == 0.5 * stage.verified_radius_m
        assert (stage.entry_x_m, stage.entry_y_m) == (previous.equilibrium.x_m, previous.equilibrium.y_m)


def test_verified_radius_is_the_last_ring_out_to_which_all_settled() -> None:
    rings = len(PROBE_RADII_M)
    every = [True] * (1 + rings * PROBE_DIRECTIONS)
    assert verified_radius_m(every) == PROBE_RADII_M[-1]
    third_ring_one_fails = list(every)
    third_ring_one_fails[1 + 2 * PROBE_DIRECTIONS + 5] = False
    assert verified_radius_m(third_ring_one_fails) == PROBE_RADII_M[1]
    assert verified_radius_m([False] + every[1:]) == 0.0
    probes = probe_scenarios(Scenario(), 10.0, 50.0)
    assert len(probes) == len(every)
    assert probes[0].initial_offset_m == (0.0, 0.0) and probes[0].controller == "linear"
    assert math.hypot(*probes[-1].initial_offset_m) == pytest.approx(PROBE_RADII_M[-1])


def test_cross_quadrant_and_too_long_schedules_are_refused() -> None:
    with pytest.raises(ParameterError, match="needs the start and target in one quadrant"):
        build(Scenario(controller="scheduled", quadrant=3, to_quadrant=4))
    eq = equilibrium_in_quadrant(10.0, 4)
    stage = Stage(eq, designed_gain(eq), eq.x_m, eq.y_m, 1.0, 2.0)
    with pytest.raises(ParameterError, match="a schedule has 1 .. 16 stages, got 17"):
        ScheduledController(TetherModel(eq.params), [stage] * 17)
