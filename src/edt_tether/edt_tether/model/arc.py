"""Exact constant-tension circular-arc solution of the massless tether (Eqs. 7-12, 20-21).

Given the chord length d = |p_AB| between B and A and the Lorentz load per unit stretched
length k = |I| B0 (N/m), the tether is a circular arc of radius R_t = T / k (Eq. 11) with
half-angle alpha = ||r'|| L / (2 R_t) (Eq. 20) and chord d = 2 R_t sin(alpha) (Eq. 21),
where the stretch is ||r'|| = 1 + T / EA (Eq. 7).

Eliminating T and ||r'|| gives one smooth scalar equation in alpha. With
alpha_min = k L / (2 EA), Eqs. (7), (11) and (20) give T = k L / (2 (alpha - alpha_min)) and
||r'|| (alpha - alpha_min) = alpha, so that Eq. (21) becomes

.. math::  g(\\alpha) = L \\sin\\alpha - d\\,(\\alpha - \\alpha_{min}) = 0 .

g is concave on (0, pi), positive at alpha_min and negative at pi, so it has exactly one root
there, which a safeguarded Halley iteration finds (:func:`edt_tether.model.kernels.concave_root`,
the kernel every path shares; this module adds the typed errors). Near the
straight tether (alpha -> alpha_min) the tension grows without bound; the solver raises
:class:`StraightTetherError` once it would exceed the tether's yield load instead of
returning a huge or non-finite number.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from edt_tether.model.errors import StraightTetherError
from edt_tether.model.kernels import arc_alpha, concave_root, guess_sin_cos

_PI = math.pi


class ArcSolution(NamedTuple):
    """Shape and load of the tether arc."""

    alpha_rad: float
    """Half-angle of the arc = angle between chord p_AB and the tether tangent at A (rad)."""
    tension_n: float
    """Constant tether tension T (N), Eq. (7)."""
    stretch: float
    """||r'|| = 1 + T / EA, ratio of stretched to unstretched length."""
    radius_m: float
    """Radius of curvature R_t = T / (|I| B0) (m), Eq. (11)."""


def straight_tether_message(chord_m: float, load_n_m: float, length_m: float, max_tension_n: float) -> str:
    """The sentence of a :class:`StraightTetherError` of the arc solve."""
    return (f"chord {chord_m:.6g} m of a {length_m:g} m tether carrying a load of {load_n_m:.4g} N/m "
            f"needs a tension above the {max_tension_n:.4g} N limit (near-straight tether)")


def straight_chord_message(ratio: float) -> str:
    """The sentence of a :class:`StraightTetherError` of :func:`inverse_sinc`."""
    return f"chord-to-arc ratio {ratio!r} is not in (0, 1): straight tether"


def inverse_sinc(ratio: float, alpha_guess_rad: float = _PI) -> float:
    """alpha in (0, pi) with sin(alpha) / alpha = ratio, for 0 < ratio < 1.

    Raises
    ------
    StraightTetherError
        If ratio >= 1 (a chord as long as the arc: straight tether).
    """
    if not 0.0 < ratio < 1.0:
        raise StraightTetherError(straight_chord_message(ratio))
    return concave_root(1.0, ratio, 0.0, 0.0, alpha_guess_rad)[0]


def solve_arc_alpha(chord_m: float, load_n_m: float, length_m: float, stiffness_n: float,
                    max_tension_n: float, alpha_guess_rad: float = _PI) -> float:
    """Half-angle alpha of the arc (:func:`edt_tether.model.kernels.arc_alpha`).

    Parameters
    ----------
    chord_m : chord length d = |p_AB| > 0 (m).
    load_n_m : Lorentz load k = |I| B0 > 0 (N/m).
    length_m, stiffness_n : unstretched length L (m) and axial stiffness EA (N).
    max_tension_n : tension above which the configuration counts as straight (N).
    alpha_guess_rad : warm start, e.g. the previous solution; any value is safe.

    Returns
    -------
    float
        alpha (rad), accurate to a few ulp.

    Raises
    ------
    StraightTetherError
        If the tension would exceed ``max_tension_n``.
    """
    alpha = arc_alpha(chord_m, load_n_m, length_m, stiffness_n, max_tension_n, alpha_guess_rad,
                      *guess_sin_cos(alpha_guess_rad))[0]
    if alpha < 0.0:
        raise StraightTetherError(straight_tether_message(chord_m, load_n_m, length_m, max_tension_n))
    return alpha


def arc_from_alpha(alpha_rad: float, load_n_m: float, length_m: float,
                   stiffness_n: float) -> ArcSolution:
    """Tension, stretch and radius belonging to a solved half-angle (Eqs. 7, 11, 20)."""
    alpha_min = load_n_m * length_m / (2.0 * stiffness_n)
    tension = load_n_m * length_m / (2.0 * (alpha_rad - alpha_min))
    return ArcSolution(alpha_rad, tension, 1.0 + tension / stiffness_n, tension / load_n_m)


def solve_arc(chord_m: float, load_n_m: float, length_m: float, stiffness_n: float,
              max_tension_n: float, alpha_guess_rad: float = _PI) -> ArcSolution:
    """Full arc solution (alpha, T, ||r'||, R_t); see :func:`solve_arc_alpha`."""
    alpha = solve_arc_alpha(chord_m, load_n_m, length_m, stiffness_n, max_tension_n,
                            alpha_guess_rad)
    return arc_from_alpha(alpha, load_n_m, length_m, stiffness_n)


def solve_arc_alpha_brentq(chord_m: float, load_n_m: float, length_m: float,
                           stiffness_n: float, max_tension_n: float) -> float:
    """Reference solve of the same arc with scipy's brentq on the original form of Eq. (21).

    Solves ||r'|| L sin(alpha) / alpha = d with ||r'|| = 1 + T/EA and T = k ||r'|| L / (2 alpha)
    written as a function of the tension, independently of the Newton form above. Used by tests
    and by the benchmark's straightforward baseline.
    """
    from scipy.optimize import brentq

    def chord_error(tension_n: float) -> float:
        stretch = 1.0 + tension_n / stiffness_n
        alpha = load_n_m * stretch * length_m / (2.0 * tension_n)
        return 2.0 * (tension_n / load_n_m) * math.sin(alpha) - chord_m if alpha < _PI else -chord_m

    alpha_min = load_n_m * length_m / (2.0 * stiffness_n)
    tension_low = load_n_m * length_m / (2.0 * (_PI - alpha_min)) * (1.0 + 1.0e-12)
    if chord_error(max_tension_n) < 0.0:
        raise StraightTetherError(straight_tether_message(chord_m, load_n_m, length_m, max_tension_n))
    tension = brentq(chord_error, tension_low, max_tension_n, xtol=1.0e-300, rtol=1.0e-15,
                     maxiter=500)
    return load_n_m * (1.0 + tension / stiffness_n) * length_m / (2.0 * tension)


def refine_arc_alpha_complex(alpha_rad: float, chord: complex, load: complex, length_m: float,
                             stiffness_n: float, iterations: int = 3) -> complex:
    """Newton-refine a converged real alpha for complex chord and load (complex-step use).

    With an imaginary perturbation of size h << 1 the imaginary part of the result is
    h * d(alpha)/d(input) to machine precision after one or two iterations.
    """
    import cmath

    alpha: complex = complex(alpha_rad)
    alpha_min = load * length_m / (2.0 * stiffness_n)
    for _ in range(iterations):
        residual = length_m * cmath.sin(alpha) - chord * (alpha - alpha_min)
        slope = length_m * cmath.cos(alpha) - chord
        alpha = alpha - residual / slope
    return alpha
