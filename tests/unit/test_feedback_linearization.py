"""Feedback linearization of x_A (Sec. V, Eqs. 32-34)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.control.base import ControlMode
from edt_tether.control.feedback_linearization import (
    OPEN_CIRCUIT_RES_U_OHM,
    FeedbackLinearizationController,
)
from edt_tether.control.reference import QuinticReference, ReferencePoint
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError, StraightTetherError
from edt_tether.model.parameters import TetherParameters

R0 = 7671.0e3
GM = 3.986004418e14
OMEGA = math.sqrt(GM / R0**3)
EA = 70e9 * math.pi * 1e-6
L = 5000.0
K1, K2 = 1e-2, 2.5e-5
MANEUVER_S = 30000.0


def _v_eq32(ref: ReferencePoint, state) -> float:
    x, x_dot = state[0], state[1]
    return ref.x_ddot_m_s2 - K1 * (x_dot - ref.x_dot_m_s) - K2 * (x - ref.x_m)


@pytest.fixture(scope="module")
def near_equilibrium_states(equilibria):
    """(quadrant, time, state) near the Res_u = 10 and 50 ohm equilibria of both quadrants, at
    times when the 10 -> 50 ohm reference is still (10 ohm) or again (50 ohm) close to them, so
    that the law tracks a small error, as in a maneuver."""
    rng = np.random.default_rng(20240607)
    windows = {10.0: (0.0, 0.03 * MANEUVER_S), 50.0: (0.97 * MANEUVER_S, 1.15 * MANEUVER_S)}
    cases = []
    for quadrant in (3, 4):
        for res_u in (10.0, 50.0):
            eq = equilibria.get(res_u, quadrant)
            for _ in range(15):
                state = eq.state + rng.normal(size=4) * np.array([40.0, 2e-3, 40.0, 2e-3])
                cases.append((quadrant, float(rng.uniform(*windows[res_u])),
                              tuple(float(v) for v in state)))
    return cases


@pytest.fixture(scope="module")
def references(equilibria):
    return {q: QuinticReference(equilibria.get(10.0, q).x_m, equilibria.get(50.0, q).x_m, MANEUVER_S)
            for q in (3, 4)}


def test_commanded_resistance_realises_eq32_exactly(near_equilibrium_states, references,
                                                    rest_acceleration, res_i: float) -> None:
    """With the commanded Res applied, Eq. (30) of the model gives x_ddot = v of Eq. (32):
    this checks the exact solve of the implicit Eq. (33)."""
    checked = 0
    for quadrant, time_s, state in near_equilibrium_states:
        reference = references[quadrant]
        law = FeedbackLinearizationController(TetherModel(), reference)
        out = law.command(time_s, state)
        if not out.authority:
            continue
        checked += 1
        res_total = out.res_u_ohm + res_i
        assert res_total > 0.0
        v = _v_eq32(reference(time_s), state)
        x, x_dot, y, y_dot = state
        ax, _ = TetherModel().accelerations(x, y, x_dot, y_dot, res_total)
        gx, _ = rest_acceleration(x, y, OMEGA)
        assert abs(ax - v) <= 1e-9 * (abs(v) + abs(gx)), (state, ax, v)
        assert out.mode == ControlMode.FEEDBACK_LINEARIZATION
        assert out.x_ref_m == pytest.approx(reference(time_s).x_m, rel=1e-15)
    assert checked >= 45  # most of the 60 states near the equilibria


def test_internal_dynamics_follow_eq34(near_equilibrium_states, references, res_i: float) -> None:
    """With x_ddot = v imposed, y_ddot is Eq. (34), written here from the paper."""
    checked = 0
    for quadrant, time_s, state in near_equilibrium_states[::3]:
        reference = references[quadrant]
        out = FeedbackLinearizationController(TetherModel(), reference).command(time_s, state)
        if not out.authority:
            continue
        checked += 1
        x, x_dot, y, y_dot = state
        ev = TetherModel().evaluate(x, y, x_dot, y_dot, out.res_u_ohm + res_i)
        sgn = math.copysign(1.0, ev.current_a)
        ca, sa = math.cos(ev.alpha_rad), math.sin(ev.alpha_rad)
        r_a3 = math.hypot(R0 + x, y) ** 3
        v = _v_eq32(reference(time_s), state)
        drive = -v + (R0 + x) * OMEGA**2 + 2 * y_dot * OMEGA - GM * (R0 + x) / r_a3
        y_ddot = (y * OMEGA**2 - 2 * x_dot * OMEGA - GM * y / r_a3
                  - (y * ca + x * sa * sgn) / (x * ca - y * sa * sgn) * drive)
        assert ev.y_ddot_m_s2 == pytest.approx(y_ddot, abs=1e-9 * OMEGA**2 * math.hypot(x, y))
    assert checked >= 12


def test_required_load_consistent_with_command(near_equilibrium_states, references, res_i: float) -> None:
    quadrant, time_s, state = near_equilibrium_states[0]
    law = FeedbackLinearizationController(TetherModel(), references[quadrant])
    tension, current, ref = law.required_load(time_s, state)
    out = law.command(time_s, state)
    assert out.authority
    x, x_dot, y, y_dot = state
    ev = TetherModel().evaluate(x, y, x_dot, y_dot, out.res_u_ohm + res_i)
    assert ev.tension_n == pytest.approx(tension, rel=1e-10)
    assert abs(ev.current_a) == pytest.approx(current, rel=1e-12)
    assert ref == references[quadrant](time_s)


def test_explicit_variant_differs_by_the_elastic_stretch(near_equilibrium_states, references,
                                                         tether_unit_vector, res_i: float) -> None:
    """The paper's variant takes alpha and R_t at the previous Res. With the exact current I and
    stretch s, and the previous stretch s_p, first-order perturbation of |I| = 2 alpha T / (s L B0),
    T = N / D(alpha), D = x cos(alpha) - y sin(alpha) sgn(I), sinc(alpha) = d / (s L) gives
    I_explicit / I - 1 = (s_p - s) [alpha'(s) (1/alpha - D'/D) - 1], alpha' = -sinc / (s sinc')."""
    rng = np.random.default_rng(7)
    checked = exact_checked = 0
    for quadrant, time_s, state in near_equilibrium_states[::2]:
        reference = references[quadrant]
        exact = FeedbackLinearizationController(TetherModel(), reference)
        tension, current, _ = exact.required_load(time_s, state)
        if not tension > 0.0:
            continue
        previous_res_u = float(rng.uniform(0.0, 300.0))
        explicit = FeedbackLinearizationController(TetherModel(), reference, implicit=False,
                                                   initial_res_u_ohm=previous_res_u)
        tension_e, current_e, _ = explicit.required_load(time_s, state)
        x, x_dot, y, y_dot = state
        model = TetherModel()
        now = model.evaluate(x, y, x_dot, y_dot, abs(model.emf(x, y)) / current)
        before = model.evaluate(x, y, x_dot, y_dot, previous_res_u + res_i)
        a, s, s_p = now.alpha_rad, now.stretch, before.stretch
        sgn = math.copysign(1.0, now.current_a)
        sinc = math.sin(a) / a
        dsinc = (a * math.cos(a) - math.sin(a)) / a**2
        da_ds = -sinc / (s * dsinc)
        d_val = x * math.cos(a) - y * math.sin(a) * sgn
        d_prime = -x * math.sin(a) - y * math.cos(a) * sgn
        predicted = (s_p - s) * (da_ds * (1.0 / a - d_prime / d_val) - 1.0)
        measured = current_e / current - 1.0
        assert abs(measured) < 1e-4  # the two variants differ very little (T/EA ~ 1e-6)
        assert measured == pytest.approx(predicted, rel=1e-2, abs=1e-12)
        checked += 1
        # with the previous Res equal to the exact one, the explicit law is exact (the explicit
        # law evaluates the model at max(previous Res_u, 0), so only for a feasible Res_u >= 0)
        exact_res_u = abs(model.emf(x, y)) / current - res_i
        if exact_res_u >= 0.0:
            explicit.previous_res_u_ohm = exact_res_u
            assert explicit.required_load(time_s, state)[1] == pytest.approx(current, rel=1e-12)
            exact_checked += 1
    assert checked >= 20
    assert exact_checked >= 8


def test_explicit_command_updates_previous_resistance(equilibria, references) -> None:
    eq = equilibria.get(10.0, 4)
    law = FeedbackLinearizationController(TetherModel(), references[4], implicit=False,
                                          initial_res_u_ohm=10.0)
    out = law.command(0.0, tuple(eq.state))
    assert law.previous_res_u_ohm == out.res_u_ohm
    # at the start equilibrium with the reference at rest, the law asks for its own Res_u
    assert out.res_u_ohm == pytest.approx(10.0, abs=1e-6)


def test_at_equilibrium_with_reference_at_rest_commands_its_resistance(equilibria, references) -> None:
    for quadrant in (3, 4):
        eq = equilibria.get(10.0, quadrant)
        law = FeedbackLinearizationController(TetherModel(), references[quadrant])
        out = law.command(0.0, tuple(eq.state))
        assert out.authority
        assert out.res_u_ohm == pytest.approx(10.0, abs=1e-6)


def test_no_authority_gives_open_circuit(equilibria) -> None:
    """A reference asking for a large outward acceleration needs T < 0 (a push)."""
    eq = equilibria.get(50.0, 4)

    def pushing_reference(_t: float) -> ReferencePoint:
        return ReferencePoint(eq.x_m, 0.0, 1.0)

    law = FeedbackLinearizationController(TetherModel(), pushing_reference, initial_res_u_ohm=50.0)
    tension, current, _ = law.required_load(0.0, tuple(eq.state))
    assert tension < 0.0
    assert current == 0.0
    out = law.command(0.0, tuple(eq.state))
    assert out.authority is False
    assert out.res_u_ohm == OPEN_CIRCUIT_RES_U_OHM == 1.0e6
    assert out.x_ref_m == eq.x_m
    assert law.previous_res_u_ohm == 50.0  # an open-circuit command is not a "previous" solve


def test_far_below_reference_also_loses_authority(equilibria, references) -> None:
    eq = equilibria.get(50.0, 4)
    state = (eq.x_m - 3000.0, 0.0, eq.y_m, 0.0)
    law = FeedbackLinearizationController(TetherModel(), lambda _t: ReferencePoint(eq.x_m + 2000.0, 0.0, 0.0),
                                          k2_per_s2=1e-3)
    assert law.command(0.0, state).authority is False


def test_straight_tether_raises(references) -> None:
    law = FeedbackLinearizationController(TetherModel(), references[4])
    with pytest.raises(StraightTetherError):
        law.command(0.0, (5001.0, 0.0, 100.0, 0.0))


@pytest.mark.parametrize(("name", "value"), [("k1_per_s", 0.0), ("k1_per_s", -1e-2), ("k2_per_s2", math.nan),
                                             ("k2_per_s2", math.inf), ("k2_per_s2", -1.0)])
def test_invalid_gains(references, name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=name):
        FeedbackLinearizationController(TetherModel(), references[4], **{name: value})


def test_heavier_subsatellite_needs_proportionally_more_current(equilibria, references) -> None:
    """T of Eq. (33) is proportional to m_A at a given state and v, and so is |I|, up to the
    elastic stretch."""
    eq = equilibria.get(50.0, 4)
    state = tuple(eq.state + np.array([10.0, 0.0, -5.0, 0.0]))
    light = FeedbackLinearizationController(TetherModel(), references[4]).required_load(1000.0, state)
    heavy_model = TetherModel(TetherParameters(subsatellite_mass_kg=60.0))
    heavy = FeedbackLinearizationController(heavy_model, references[4]).required_load(1000.0, state)
    # ... up to the elastic stretch: alpha moves with T / EA (Eq. 7), and D(alpha) with it
    assert heavy[0] == pytest.approx(2.0 * light[0], rel=heavy[0] / EA)
    assert heavy[0] != pytest.approx(2.0 * light[0], rel=1e-12)  # the stretch is resolved
    # |I| = 2 alpha T / (s L B0): s changes with T by T/EA only
    assert heavy[1] == pytest.approx(2.0 * light[1], rel=10 * heavy[0] / EA)
