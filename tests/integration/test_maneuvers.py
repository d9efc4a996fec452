"""Closed-loop maneuvers of the paper (Sec. V, Figs. 8-10) and the simulator's run outcome."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.analysis.maneuvers import FL_FIGURES, SETTLE_WINDOW_S
from edt_tether.control.base import ControlMode
from edt_tether.scenario import Scenario, build
from edt_tether.simulation import simulate
from maneuver_cases import (
    CONVERGENCE_X_TOLERANCE_M,
    CONVERGENCE_Y_BOUND_M,
    PAPER_FL_MANEUVERS,
    RES_I_OHM,
    SETTLE_S,
    maneuver_scenario,
)

OMEGA = math.sqrt(3.986004418e14 / 7671.0e3**3)


def test_scenarios_match_the_reproduction_definitions() -> None:
    """The maneuvers here are the ones the report reproduces (analysis/maneuvers.py)."""
    assert FL_FIGURES == PAPER_FL_MANEUVERS
    assert SETTLE_WINDOW_S == SETTLE_S


@pytest.mark.parametrize("name", sorted(PAPER_FL_MANEUVERS))
def test_fl_maneuver_reaches_the_target_with_res_above_res_i(runs, name: str) -> None:
    """Sec. V: x_A reaches x_A* and Res > Res_i throughout (Res_u > 0)."""
    scenario = maneuver_scenario(name)
    result = runs.get(scenario)
    target = result.setup.target
    assert result.failure is None
    # the run covered the whole maneuver and settle window
    assert result.time_s[-1] == pytest.approx(scenario.maneuver_time_s + SETTLE_S)
    states = result.state_array
    start = result.setup.start
    assert (target.res_u_ohm, target.quadrant) == (scenario.to_res_u_ohm, scenario.quadrant)
    assert (start.res_u_ohm, start.quadrant) == (scenario.from_res_u_ohm, scenario.quadrant)
    # the target is a rest point of the model (the equilibrium the maneuver is meant to reach)
    res_total = scenario.to_res_u_ohm + RES_I_OHM
    ax, ay = result.setup.model.accelerations(target.x_m, target.y_m, 0.0, 0.0, res_total)
    assert math.hypot(ax, ay) < 1e-9 * OMEGA**2 * 5000.0
    # A started at the start equilibrium, far from the target
    assert abs(states[0, 0] - target.x_m) > 500.0
    # reaches x_A*: the documented tolerance
    assert abs(states[-1, 0] - target.x_m) <= CONVERGENCE_X_TOLERANCE_M
    after = np.asarray(result.time_s) >= scenario.maneuver_time_s
    assert np.max(np.abs(states[after, 2] - target.y_m)) <= CONVERGENCE_Y_BOUND_M
    # x_A stays at x_A* over the whole settle window, not only at the last sample
    assert np.max(np.abs(states[after, 0] - target.x_m)) <= 10.0 * CONVERGENCE_X_TOLERANCE_M
    # Res > Res_i throughout: every command and every applied value has Res_u > 0
    commanded = np.asarray(result.res_u_commanded_ohm)
    applied = np.asarray(result.res_u_applied_ohm)
    assert np.min(commanded) > 0.0 and np.min(applied) > 0.0
    assert np.min(applied + RES_I_OHM) > RES_I_OHM
    np.testing.assert_array_equal(applied, commanded)  # ideal actuator: nothing clamped
    assert result.authority_lost_count == 0
    assert set(result.modes) == {int(ControlMode.FEEDBACK_LINEARIZATION)}
    # and the run's own summary says the same
    summary = result.summary()
    assert summary["ok"] is True and summary["converged"] is True
    assert summary["infeasible_command_count"] == 0
    assert summary["res_total_min_ohm"] == pytest.approx(float(np.min(applied)) + RES_I_OHM, rel=1e-12)
    assert summary["res_u_commanded_min_ohm"] == pytest.approx(float(np.min(commanded)), rel=1e-12)
    assert summary["final_error_m"] == pytest.approx(
        math.hypot(states[-1, 0] - target.x_m, states[-1, 2] - target.y_m), rel=1e-12)
    assert summary["y_peak_to_peak_after_maneuver_m"] == pytest.approx(float(np.ptp(states[after, 2])),
                                                                       rel=1e-12)


@pytest.mark.parametrize("name", sorted(PAPER_FL_MANEUVERS))
def test_fl_tracks_the_reference_during_the_maneuver(runs, name: str) -> None:
    """Eq. (32): with x_A_ddot = v the x error decays from zero; it stays small all along."""
    result = runs.get(maneuver_scenario(name))
    x = result.state_array[:, 0]
    x_ref = np.asarray(result.x_ref_m)
    span = abs(x_ref[-1] - x_ref[0])
    assert span > 500.0
    # only the integration between control instants separates x_A from x_Ad
    assert np.max(np.abs(x - x_ref)) < 0.01 * span


def test_fig9_faster_maneuver_leaves_larger_y_oscillation(runs) -> None:
    """Sec. V, Fig. 9 vs Fig. 8: the same maneuver in 12,000 s excites y_A more."""
    fig8 = runs.get(maneuver_scenario("fig8")).summary()
    fig9 = runs.get(maneuver_scenario("fig9")).summary()
    assert fig9["y_peak_to_peak_after_maneuver_m"] > 2.0 * fig8["y_peak_to_peak_after_maneuver_m"]


def test_explicit_eq33_variant_differs_little(runs) -> None:
    """The paper's previous-step evaluation of Eq. (33) against the exact solve, on Fig. 8."""
    exact = runs.get(maneuver_scenario("fig8"))
    explicit = runs.get(maneuver_scenario("fig8", implicit_fl=False))
    assert explicit.summary()["converged"]
    res_difference = np.max(np.abs(np.asarray(exact.res_u_commanded_ohm) - explicit.res_u_commanded_ohm))
    delta = exact.state_array - explicit.state_array
    assert 0.0 < res_difference < 1e-3  # ohm, against commands of 10-50 ohm
    assert np.max(np.hypot(delta[:, 0], delta[:, 2])) < 1e-2  # m


def test_hybrid_hands_over_after_the_maneuver_and_settles(runs) -> None:
    scenario = maneuver_scenario("fig8", controller="hybrid")
    result = runs.get(scenario)
    summary = result.summary()
    switch = summary["hybrid_switch_time_s"]
    assert switch is not None and scenario.maneuver_time_s <= switch < scenario.duration_s
    modes = np.asarray(result.modes)
    times = np.asarray(result.time_s)
    assert np.all(modes[times < switch] == int(ControlMode.FEEDBACK_LINEARIZATION))
    assert np.all(modes[times >= switch] == int(ControlMode.HYBRID_LINEAR))
    # the linear law removes the y oscillation the FL law leaves (Sec. V, last paragraph)
    assert summary["converged"] and summary["final_error_m"] < 1.0
    assert summary["res_total_min_ohm"] > RES_I_OHM


def test_potentiometer_actuator_run_stays_in_its_range(runs) -> None:
    scenario = maneuver_scenario("fig8", actuator="potentiometer")
    result = runs.get(scenario)
    applied = np.asarray(result.res_u_applied_ohm)
    cfg = scenario.potentiometer
    assert np.all((applied >= cfg.min_ohm) & (applied <= cfg.max_ohm))
    # quantized to 0.1 ohm steps
    steps = applied / cfg.quantization_ohm
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    # rate limit between samples
    max_move = cfg.rate_limit_ohm_s * scenario.control_period_s + cfg.quantization_ohm
    assert np.max(np.abs(np.diff(applied))) <= max_move
    assert result.summary()["converged"]


def test_cross_quadrant_maneuver_fails_with_zero_current(runs) -> None:
    """Sec. V: a maneuver from quadrant 3 to quadrant 4 must cross B's orbit circle, where the
    current, the only actuator, vanishes: the run ends with a ZeroCurrentError event."""
    scenario = maneuver_scenario("fig8", to_quadrant=4)
    result = runs.get(scenario)
    summary = result.summary()
    assert summary["ok"] is False and summary["converged"] is False
    assert "ZeroCurrentError" in summary["failure"]
    assert summary["failure"].split()[:2] == ["plant", "at"]  # a sentence saying where and when
    assert result.time_s[-1] < scenario.duration_s
    assert result.setup.start.quadrant == 3 and result.setup.target.quadrant == 4
    # it ended next to B's orbit circle, x_A = -y_A^2 / (2 R0) ~ -1 m
    x, _, y, _ = result.states[-1]
    assert abs(x + y * y / (2.0 * 7671.0e3)) < 100.0


def test_divergence_event_ends_the_run() -> None:
    """Fig. 5's linear law with the resistor clamped at Res_u >= 0 drifts away (docs/control.md);
    with a 200 m divergence margin the run ends early with a divergence sentence."""
    scenario = Scenario(controller="linear", from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=4,
                        duration_s=60000.0, divergence_error_m=200.0)
    result = simulate(scenario)
    summary = result.summary()
    assert summary["ok"] is False and summary["converged"] is False
    failure = summary["failure"]
    assert failure.startswith("diverged:")
    start, target = result.setup.start, result.setup.target
    limit = 200.0 + math.hypot(start.x_m - target.x_m, start.y_m - target.y_m)
    assert f"{limit:.0f} m" in failure
    assert result.time_s[-1] < scenario.duration_s
    # the recorded samples were all inside the limit (the run ends at the first one outside)
    states = result.state_array
    assert np.max(np.hypot(states[:, 0] - target.x_m, states[:, 2] - target.y_m)) <= limit


def test_reference_integrator_agrees_within_a_centimetre() -> None:
    """RK4 with 5 s substeps vs scipy DOP853 (rtol 1e-9) with a brentq arc solve, first 6,000 s
    of Fig. 8: every sampled state within 1 cm."""
    scenario = maneuver_scenario("fig8", duration_s=6000.0)
    fast = simulate(build(scenario))
    reference = simulate(build(scenario), reference_integrator=True)
    assert fast.failure is None and reference.failure is None
    assert fast.time_s == reference.time_s
    delta = fast.state_array - reference.state_array
    assert np.max(np.hypot(delta[:, 0], delta[:, 2])) < 0.01
    moved = fast.state_array[-1] - fast.state_array[0]
    assert math.hypot(moved[0], moved[2]) > 10.0  # a real trajectory, not a rest point
