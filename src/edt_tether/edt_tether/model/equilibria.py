"""Relative equilibria of the tether (Sec. III, Eqs. 22-27).

At a relative equilibrium the rates vanish and Eq. (15) reduces to Eq. (22): the tether
force -T u_hat balances gravity and the centrifugal force on A. Because the arc shape is
fixed by the chord length up to the tiny elastic stretch, this splits into

- a direction condition: the rest acceleration g(x, y) is parallel to u_hat(x, y);
- a magnitude condition: T = m_A g . u_hat > 0, which fixes |I| and hence Res (Eq. 23).

The direction condition does not depend on Res, so a grid scan over the lower half plane
finds every crossing of both conditions; each is then polished with scipy's ``root`` on the
exact elastic model.

On B's own orbit circle R_A = R0 (x_A = -y_A^2 / (2 R0)) both the EMF (Eq. 14 is
proportional to R_A^2 - R0^2) and the gravity-minus-centrifugal force vanish, so the residual
of Eq. (22) tends to zero there with a slack, zero-current tether: a continuum of degenerate
co-orbital "equilibria" along e_theta. Roots with |I| below ``DEGENERATE_CURRENT_A`` are
those points and are not reported (docs/model.md explains them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError, TetherModelError
from edt_tether.model.linearization import Linearization, linearize
from edt_tether.model.parameters import TetherParameters

#: Roots of Eq. (22) with less current than this (A) are the degenerate co-orbital points.
DEGENERATE_CURRENT_A = 1.0e-4


@dataclass(frozen=True)
class Equilibrium:
    """One relative equilibrium of subsatellite A."""

    x_m: float
    y_m: float
    res_u_ohm: float
    res_total_ohm: float
    quadrant: int
    tension_n: float
    current_a: float
    alpha_rad: float
    linearization: Linearization

    @property
    def state(self) -> np.ndarray:
        """Z* = [x_A, 0, y_A, 0]."""
        return np.array([self.x_m, 0.0, self.y_m, 0.0])

    @property
    def unstable(self) -> bool:
        return bool(np.any(self.linearization.eigenvalues.real > 0.0))


def _inverse_sinc(ratio: np.ndarray) -> np.ndarray:
    """alpha in (0, pi) with sin(alpha)/alpha = ratio, ratio in (0, 1); Newton on a concave g."""
    alpha = np.full_like(ratio, math.pi)
    for _ in range(60):
        residual = np.sin(alpha) - ratio * alpha
        slope = np.cos(alpha) - ratio
        alpha = np.clip(alpha - residual / slope, 1e-9, math.pi)
    return alpha


def _scan_conditions(params: TetherParameters, chord: np.ndarray, angle: np.ndarray):
    """Direction condition and implied total resistance on a (chord, angle) grid."""
    omega = params.orbital_rate_rad_s
    x = chord * np.cos(angle)
    y = chord * np.sin(angle)
    alpha = _inverse_sinc(chord / params.tether_length_m)
    quadratic = 0.5 if params.include_quadratic_emf else 0.0
    emf = params.field_tesla * omega * (params.orbit_radius_m * x + quadratic * chord**2)
    sign = np.where(emf > 0.0, 1.0, -1.0)
    u_x = (x * np.cos(alpha) - sign * y * np.sin(alpha)) / chord
    u_y = (y * np.cos(alpha) + sign * x * np.sin(alpha)) / chord
    radial = params.orbit_radius_m + x
    gravity = params.gm_m3_s2 / (radial**2 + y**2) ** 1.5
    g_x = radial * (omega**2 - gravity)
    g_y = y * (omega**2 - gravity)
    direction = g_x * u_y - g_y * u_x
    tension = params.subsatellite_mass_kg * (g_x * u_x + g_y * u_y)
    with np.errstate(divide="ignore", invalid="ignore"):
        current = 2.0 * alpha * tension / (params.tether_length_m * params.field_tesla)
        res_total = np.where(tension > 0.0, np.abs(emf) / current, np.inf)
    return direction, res_total


def _sign_change(values: np.ndarray) -> np.ndarray:
    corners = np.stack([values[:-1, :-1], values[1:, :-1], values[:-1, 1:], values[1:, 1:]])
    return (corners.min(axis=0) <= 0.0) & (corners.max(axis=0) >= 0.0) & np.all(np.isfinite(corners), axis=0)


def find_equilibria(res_u_ohm: float, params: TetherParameters | None = None,
                    quadrants: tuple[int, ...] = (3, 4), chord_points: int = 400,
                    angle_points: int = 720) -> list[Equilibrium]:
    """All relative equilibria for a control resistance ``res_u_ohm`` in the given quadrants.

    Raises
    ------
    ParameterError
        If ``res_u_ohm`` is negative or not finite, or a quadrant is not 3 or 4.
    """
    params = params if params is not None else TetherParameters()
    if not (math.isfinite(res_u_ohm) and res_u_ohm >= 0.0):
        raise ParameterError(f"res_u_ohm = {res_u_ohm!r} must be finite and >= 0")
    if any(q not in (3, 4) for q in quadrants):
        raise ParameterError(f"quadrants {quadrants!r} must each be 3 or 4")
    res_total = res_u_ohm + params.inherent_resistance_ohm
    length = params.tether_length_m
    # Denser near the straight tether, where the high-resistance equilibria sit.
    chord = length * (1.0 - np.geomspace(0.98, 1e-10, chord_points))
    angle = np.linspace(-math.pi + 1e-6, -1e-6, angle_points)
    chord_grid, angle_grid = np.meshgrid(chord, angle, indexing="ij")
    direction, implied = _scan_conditions(params, chord_grid, angle_grid)
    with np.errstate(divide="ignore", invalid="ignore"):
        magnitude = np.log(implied / res_total)
    cells = np.argwhere(_sign_change(direction) & _sign_change(magnitude))
    model = TetherModel(params)
    found: list[Equilibrium] = []
    for i, j in cells:
        guess = 0.5 * (chord[i] + chord[i + 1]), 0.5 * (angle[j] + angle[j + 1])
        equilibrium = polish(model, res_u_ohm, res_total, guess[0] * math.cos(guess[1]),
                              guess[0] * math.sin(guess[1]))
        if equilibrium is None or equilibrium.quadrant not in quadrants:
            continue
        if all(math.hypot(e.x_m - equilibrium.x_m, e.y_m - equilibrium.y_m) > 1e-3 for e in found):
            found.append(equilibrium)
    return sorted(found, key=lambda e: (e.quadrant, -abs(e.x_m)))


def rest_point(model: TetherModel, res_total_ohm: float,
               guess_m: tuple[float, float]) -> tuple[float, float, float, float]:
    """A zero of the accelerations of Eqs. (30)-(31) at rest (x_dot = y_dot = 0) near ``guess_m``.

    Returns ``(x_m, y_m, residual_x_m, residual_y_m)``: the point hybr stopped at and the
    accelerations there divided by w^2 (m), so that the caller judges convergence by the
    residual (hybr may stop on "xtol too small" at a converged point). Where the model
    raises (straight tether, zero current) the residual is a large constant, which steers
    the solver back into the valid region.
    """
    scale = model.orbital_rate_rad_s**2

    def residual(position: np.ndarray) -> list[float]:
        try:
            ax, ay = model.accelerations(position[0], position[1], 0.0, 0.0, res_total_ohm)
        except TetherModelError:
            return [1e3, 1e3]
        return [ax / scale, ay / scale]

    solution = root(residual, list(guess_m), method="hybr", options={"xtol": 1e-13})
    rest_x, rest_y = residual(solution.x)
    return float(solution.x[0]), float(solution.x[1]), float(rest_x), float(rest_y)


def polish(model: TetherModel, res_u_ohm: float, res_total: float, x_guess: float,
           y_guess: float) -> Equilibrium | None:
    """The equilibrium near a guess, or None (no convergence, y >= 0, or a degenerate point)."""
    x, y, rest_x, rest_y = rest_point(model, res_total, (x_guess, y_guess))
    if max(abs(rest_x), abs(rest_y)) > 1e-6 or y >= 0.0:
        return None
    try:
        evaluation = model.evaluate(x, y, 0.0, 0.0, res_total)
        lin = linearize(model, [x, 0.0, y, 0.0], res_total)
    except TetherModelError:
        return None
    if abs(evaluation.current_a) < DEGENERATE_CURRENT_A:
        return None
    return Equilibrium(x, y, res_u_ohm, res_total, 4 if x > 0.0 else 3, evaluation.tension_n,
                       evaluation.current_a, evaluation.alpha_rad, lin)


def equilibrium_in_quadrant(res_u_ohm: float, quadrant: int,
                            params: TetherParameters | None = None) -> Equilibrium:
    """The equilibrium of the paper's family in one quadrant (the largest |x_A| if several).

    Raises
    ------
    ParameterError
        If no equilibrium exists for these arguments.
    """
    candidates = find_equilibria(res_u_ohm, params, (quadrant,))
    if not candidates:
        raise ParameterError(
            f"no relative equilibrium in quadrant {quadrant} for res_u_ohm = {res_u_ohm:g}")
    return max(candidates, key=lambda e: abs(e.x_m))
