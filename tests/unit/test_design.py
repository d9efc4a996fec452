"""The designed gain (LQR with a prescribed degree of stability) and a run's settling verdict."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.control import design, domain
from edt_tether.control.linear import PAPER_POLES_PER_S, placed_gain
from edt_tether.model.equilibria import equilibrium_in_quadrant
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario, build, linear_gain


@pytest.mark.parametrize(("res_u", "quadrant"), [(10.0, 4), (50.0, 3), (120.0, 4), (300.0, 3)])
def test_every_closed_loop_pole_is_left_of_minus_a_w(res_u: float, quadrant: int) -> None:
    eq = equilibrium_in_quadrant(res_u, quadrant)
    poles = design.closed_loop_poles(eq, design.designed_gain(eq))
    omega = eq.params.orbital_rate_rad_s
    assert np.all(poles.real < -design.DEGREE_OF_STABILITY * omega)


def test_the_gain_solves_the_riccati_equation_of_the_scaled_model() -> None:
    from scipy.linalg import solve_continuous_are

    eq = equilibrium_in_quadrant(120.0, 4)
    scale, omega, res_star = design.scaling(eq)
    lin = eq.linearization
    a = np.linalg.inv(scale) @ lin.a_matrix @ scale / omega + design.DEGREE_OF_STABILITY * np.eye(4)
    b = (np.linalg.inv(scale) @ lin.b_vector * res_star / omega).reshape(4, 1)
    p = solve_continuous_are(a, b, np.eye(4), np.array([[design.CONTROL_WEIGHT]]))
    residual = a.T @ p + p @ a - p @ b @ b.T @ p / design.CONTROL_WEIGHT + np.eye(4)
    assert np.max(np.abs(residual)) < 1e-8 * np.max(np.abs(p))
    scaled_gain = np.asarray(design.designed_gain(eq)) @ scale / res_star
    np.testing.assert_allclose(scaled_gain, (b.T @ p).ravel() / design.CONTROL_WEIGHT, rtol=1e-9)


def test_designed_gain_is_much_smaller_than_the_paper_poles_near_vertical() -> None:
    eq = equilibrium_in_quadrant(300.0, 4)
    paper = np.abs(placed_gain(eq, tuple(complex(p) for p in PAPER_POLES_PER_S)))
    ours = np.abs(design.designed_gain(eq))
    # the position gain asks for less resistance change per metre than the paper's poles' gain
    assert ours[0] < 0.2 * paper[0]


def test_scenario_picks_the_gain_by_its_key() -> None:
    eq = equilibrium_in_quadrant(50.0, 4)
    assert linear_gain(Scenario(linear_gain="designed"), eq) == design.designed_gain(eq)
    assert linear_gain(Scenario(), eq) == placed_gain(eq, tuple(complex(p) for p in PAPER_POLES_PER_S))
    law = build(
        Scenario(controller="linear", linear_gain="designed", to_res_u_ohm=50.0, quadrant=4)
    ).controller
    assert tuple(law.gain) == design.designed_gain(eq)
    with pytest.raises(ParameterError, match="linear_gain = 'lqr' must be one of 'poles', 'designed'"):
        Scenario.from_dict({"linear_gain": "lqr"})


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"degree_of_stability": -0.1}, "degree_of_stability = -0.1 must be finite and >= 0"),
        ({"control_weight": 0.0}, "control_weight = 0.0 must be finite and > 0"),
        ({"control_weight": math.nan}, "control_weight = nan must be finite and > 0"),
    ],
)
def test_bad_design_constants_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        design.lqr_gain(equilibrium_in_quadrant(10.0, 4), **kwargs)


def _summary(**changes):
    values = {
        "ok": True,
        "failure": None,
        "infeasible_command_count": 0,
        "res_u_commanded_min_ohm": 3.0,
        "final_error_m": 0.5,
    }
    values.update(changes)
    return values


@pytest.mark.parametrize(
    ("changes", "kind", "sentence"),
    [
        ({}, domain.SETTLED, None),
        (
            {
                "ok": False,
                "failure": "diverged: A is more than 3100 m from the target equilibrium at t = 5 s",
            },
            domain.DIVERGED,
            "diverged: A is more than 3100 m from the target equilibrium at t = 5 s",
        ),
        (
            {"ok": False, "failure": "plant at t = 0 s: StraightTetherError: x"},
            domain.MODEL_EVENT,
            "plant at t = 0 s: StraightTetherError: x",
        ),
        (
            {"infeasible_command_count": 7, "res_u_commanded_min_ohm": -41.84},
            domain.ACTUATOR_RANGE,
            "asked 7 times for Res_u below the actuator's range (lowest -41.8 ohm)",
        ),
        (
            {"final_error_m": 1.5},
            domain.NOT_SETTLED,
            "ended 1.5 m from the equilibrium (settled: within 1 m)",
        ),
    ],
)
def test_verdict_of_a_summary(changes: dict, kind: str, sentence: str | None) -> None:
    verdict = domain.verdict(_summary(**changes))
    assert verdict == domain.Verdict(kind == domain.SETTLED, kind, sentence)
