"""Exact circular-arc solve of the massless tether (Eqs. 7, 11, 20, 21)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model.arc import (
    inverse_sinc,
    solve_arc,
    solve_arc_alpha,
    solve_arc_alpha_brentq,
)
from edt_tether.model.errors import StraightTetherError
from edt_tether.model.parameters import TetherParameters
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

_P = TetherParameters()
L = _P.tether_length_m
EA = _P.axial_stiffness_n
T_MAX = _P.max_tension_n
EPS = np.finfo(float).eps

LOADS = [1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2]
CHORD_FRACTIONS = [0.01, 0.05, 0.2, 0.5, 0.8, 0.95, 0.99, 0.999, 0.9999, 0.99999, 0.999999,
                   1.0, 1.00005, 1.0001, 1.0003, 1.00049]


def _alpha_min(load: float) -> float:
    return load * L / (2.0 * EA)


def _root_tolerance(alpha: float, chord: float) -> float:
    """Absolute accuracy attainable for the root of g(a) = L sin a - d (a - a_min): rounding of g
    (a few ulp of L sin a and d a) divided by |g'(a)|, plus a relative floor."""
    slope = abs(L * math.cos(alpha) - chord)
    return 1e-13 * alpha + 8.0 * EPS * (L * abs(math.sin(alpha)) + chord * alpha) / slope


def _grid():
    for load in LOADS:
        for fraction in CHORD_FRACTIONS:
            yield load, fraction * L


def _solve_or_none(chord: float, load: float):
    try:
        return solve_arc(chord, load, L, EA, T_MAX)
    except StraightTetherError:
        return None


@pytest.mark.parametrize("load", LOADS)
def test_identities_over_chord_grid(load: float) -> None:
    solved = 0
    for fraction in CHORD_FRACTIONS:
        chord = fraction * L
        arc = _solve_or_none(chord, load)
        if arc is None:
            continue
        solved += 1
        alpha, tension, stretch, radius = arc
        assert 0.0 < alpha < math.pi
        assert 0.0 < tension <= T_MAX
        # Eq. (21): chord = 2 R_t sin(alpha)
        assert 2.0 * radius * math.sin(alpha) == pytest.approx(chord, rel=1e-12)
        # Eq. (20): alpha = ||r'|| L / (2 R_t)
        assert stretch * L / (2.0 * radius) == pytest.approx(alpha, rel=1e-12)
        # Eq. (11): R_t = T / (|I| B0) = T / k
        assert tension / load == pytest.approx(radius, rel=1e-12)
        # Eq. (7): ||r'|| = 1 + T / EA
        assert stretch - 1.0 == pytest.approx(tension / EA, rel=1e-9, abs=1e-15)
    # Every load in the grid has a solution at least for all slack chords (d < 0.99 L).
    assert solved >= 6


def test_grid_covers_the_straight_limit() -> None:
    """The grid reaches beyond L (stretch) and into the StraightTetherError region."""
    straight = [(k, d) for k, d in _grid() if _solve_or_none(d, k) is None]
    stretched = [(k, d) for k, d in _grid() if d > L and _solve_or_none(d, k) is not None]
    assert straight, "grid never reached the straight limit"
    assert stretched, "grid never solved a chord longer than the unstretched length"


@pytest.mark.parametrize("load", LOADS)
def test_newton_agrees_with_brentq(load: float) -> None:
    for fraction in CHORD_FRACTIONS:
        chord = fraction * L
        try:
            newton = solve_arc_alpha(chord, load, L, EA, T_MAX)
        except StraightTetherError:
            with pytest.raises(StraightTetherError):
                solve_arc_alpha_brentq(chord, load, L, EA, T_MAX)
            continue
        reference = solve_arc_alpha_brentq(chord, load, L, EA, T_MAX)
        # Both solve a problem whose condition number grows near the straight tether.
        assert abs(newton - reference) <= 4.0 * _root_tolerance(newton, chord) + 1e-12 * newton, (
            fraction, newton, reference)


@pytest.mark.parametrize("load", [1e-10, 1e-7, 1e-4, 1e-2])
@pytest.mark.parametrize("position", [1e-9, 1e-6, 1e-3, 0.1, 0.5, 0.95])
def test_recovers_alpha_of_a_constructed_arc(load: float, position: float) -> None:
    """Forward construction (well conditioned): pick alpha between the straight limit
    (T = T_max) and pi, get T from Eqs. (7), (11), (20) and the chord from Eq. (21); the
    solver must give that alpha and T back."""
    alpha_low = _alpha_min(load) + load * L / (2.0 * T_MAX)
    alpha = alpha_low + position * (math.pi - alpha_low)
    tension = load * L / (2.0 * (alpha - _alpha_min(load)))
    radius = tension / load
    assert (1.0 + tension / EA) * L / (2.0 * radius) == pytest.approx(alpha, rel=1e-14)
    chord = 2.0 * radius * math.sin(alpha)
    solved = solve_arc(chord, load, L, EA, T_MAX)
    tol = _root_tolerance(alpha, chord)
    assert abs(solved.alpha_rad - alpha) <= tol
    # T = kL / (2 (alpha - alpha_min)) inherits the relative error of alpha - alpha_min
    assert solved.tension_n == pytest.approx(tension, rel=2.0 * tol / (alpha - _alpha_min(load)) + 1e-12)
    assert solved.tension_n <= T_MAX


@pytest.mark.parametrize(("chord_fraction", "load"), [(0.3, 1e-3), (0.9, 1e-6), (0.9999, 1e-8),
                                                      (0.99999, 1e-10), (1.0002, 1e-7)])
@pytest.mark.parametrize("guess", [math.pi, 3.0, 1.0, 0.1, 1e-3, 1e-12, 0.0, -1.0, 10.0, math.inf, math.nan])
def test_warm_start_does_not_change_alpha(chord_fraction: float, load: float, guess: float) -> None:
    chord = chord_fraction * L
    cold = solve_arc_alpha(chord, load, L, EA, T_MAX)
    warm = solve_arc_alpha(chord, load, L, EA, T_MAX, guess)
    assert warm == pytest.approx(cold, rel=1e-13, abs=_root_tolerance(cold, chord))


def test_guess_close_to_the_root_from_either_side() -> None:
    chord, load = 0.7 * L, 1e-4
    root = solve_arc_alpha(chord, load, L, EA, T_MAX)
    for guess in (root * (1 - 1e-9), root * (1 + 1e-9), root * 0.5, root * 1.5):
        assert solve_arc_alpha(chord, load, L, EA, T_MAX, guess) == pytest.approx(root, rel=1e-14)


@pytest.mark.parametrize("load", [1e-10, 1e-6, 1e-3, 1e-2])
def test_straight_limit_raises_just_beyond_max_tension(load: float) -> None:
    """At T = T_max the chord is d_lim (Eqs. 7, 11, 20, 21); slightly longer chords raise."""
    alpha_at_limit = _alpha_min(load) + load * L / (2.0 * T_MAX)
    chord_limit = L * math.sin(alpha_at_limit) / (alpha_at_limit - _alpha_min(load))
    inside = solve_arc(chord_limit * (1.0 - 1e-9), load, L, EA, T_MAX)
    assert math.isfinite(inside.tension_n)
    assert inside.tension_n <= T_MAX
    for factor in (1.0 + 1e-9, 1.0 + 1e-6, 1.01, 2.0):
        with pytest.raises(StraightTetherError, match="limit"):
            solve_arc(chord_limit * factor, load, L, EA, T_MAX)
        with pytest.raises(StraightTetherError, match="limit"):
            solve_arc_alpha_brentq(chord_limit * factor, load, L, EA, T_MAX)


@pytest.mark.parametrize("max_tension", [0.1, 1.0, 110.0])
def test_tension_never_exceeds_the_configured_limit(max_tension: float) -> None:
    load = 1e-5
    tensions, raised = [], 0
    for fraction in np.linspace(0.9, 1.001, 400):
        try:
            arc = solve_arc(fraction * L, load, L, EA, max_tension)
        except StraightTetherError:
            raised += 1
            continue
        assert math.isfinite(arc.tension_n)
        tensions.append(arc.tension_n)
        assert arc.tension_n <= max_tension * (1.0 + 1e-12)
    # the sweep crossed the limit: solutions below it, typed errors above it
    assert len(tensions) > 10
    assert raised > 0
    assert tensions == sorted(tensions)  # straighter tether, more tension


def test_chord_longer_than_fully_stretched_tether_raises() -> None:
    with pytest.raises(StraightTetherError):
        solve_arc(L * (1.0 + 2.0 * T_MAX / EA), 1e-10, L, EA, T_MAX)


@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.7, 0.95, 0.999])
@pytest.mark.parametrize("load", [1e-16, 1e-14, 1e-12])
def test_vanishing_load_gives_inextensible_arc(fraction: float, load: float) -> None:
    """I -> 0: T -> 0, stretch -> 1 and alpha -> inverse sinc(d / L)."""
    chord = fraction * L
    arc = solve_arc(chord, load, L, EA, T_MAX)
    alpha0 = brentq(lambda a: math.sin(a) / a - fraction, 1e-9, math.pi, xtol=1e-15, rtol=1e-15)
    assert arc.alpha_rad == pytest.approx(alpha0, rel=1e-9)
    # T = k L / (2 (alpha - alpha_min)) -> k L / (2 alpha0)
    assert arc.tension_n == pytest.approx(load * L / (2.0 * alpha0), rel=1e-9)
    assert abs((arc.stretch - 1.0) - arc.tension_n / EA) <= EPS
    assert arc.stretch - 1.0 < 1e-12


@pytest.mark.parametrize("ratio", [1e-6, 0.01, 0.2, 0.5, 0.6366197723675814, 0.9, 0.99, 1 - 1e-6, 1 - 1e-10])
def test_inverse_sinc(ratio: float) -> None:
    alpha = inverse_sinc(ratio)
    assert 0.0 < alpha < math.pi
    assert math.sin(alpha) / alpha == pytest.approx(ratio, rel=1e-13, abs=4 * EPS)
    if ratio < 1 - 1e-5:
        reference = brentq(lambda a: math.sin(a) - ratio * a, 1e-12, math.pi, xtol=1e-15, rtol=1e-15)
        assert alpha == pytest.approx(reference, rel=1e-12)
    else:
        # Small-angle series: sin(a)/a = 1 - a^2/6 + a^4/120 -> a ~ sqrt(6 (1 - r)) (1 + 3(1 - r)/20)
        series = math.sqrt(6.0 * (1.0 - ratio)) * (1.0 + 0.15 * (1.0 - ratio))
        assert alpha == pytest.approx(series, rel=1e-4)


def test_inverse_sinc_of_two_over_pi_is_half_pi() -> None:
    assert inverse_sinc(2.0 / math.pi) == pytest.approx(math.pi / 2.0, rel=1e-14)


@pytest.mark.parametrize("ratio", [0.0, 1.0, 1.5, -0.2, math.nan, math.inf])
def test_inverse_sinc_rejects_ratio_outside_open_interval(ratio: float) -> None:
    with pytest.raises(StraightTetherError, match="ratio"):
        inverse_sinc(ratio)


@settings(max_examples=400, deadline=None, database=None)
@given(chord=st.floats(0.01 * L, 1.01 * L), load=st.floats(1e-12, 10.0),
       guess=st.floats(allow_nan=True, allow_infinity=True))
def test_property_no_nan_ever(chord: float, load: float, guess: float) -> None:
    """Any finite input in range: a finite solution satisfying Eqs. (7), (11), (20), (21) with
    T <= T_max, or a StraightTetherError; never NaN, inf or another exception."""
    try:
        arc = solve_arc(chord, load, L, EA, T_MAX, guess)
    except StraightTetherError:
        return
    assert all(math.isfinite(v) for v in arc)
    assert 0.0 < arc.alpha_rad < math.pi
    assert 0.0 < arc.tension_n <= T_MAX * (1.0 + 1e-12)
    chord_error = abs(2.0 * arc.radius_m * math.sin(arc.alpha_rad) - chord)
    # rounding of alpha (a few ulp) propagated through d(chord)/d(alpha) = 2 R_t cos(alpha)
    assert chord_error <= 1e-12 * chord + 16 * EPS * arc.alpha_rad * 2.0 * arc.radius_m
    assert arc.stretch * L / (2.0 * arc.radius_m) == pytest.approx(arc.alpha_rad, rel=1e-12)
    assert arc.radius_m == pytest.approx(arc.tension_n / load, rel=1e-12)
