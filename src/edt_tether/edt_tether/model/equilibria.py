"""Relative equilibria of the tether (Sec. III, Eqs. 22-27).

At a relative equilibrium the rates vanish and Eq. (15) reduces to Eq. (22): the tether
force -T u_hat balances gravity and the centrifugal force on A. Because the arc shape is
fixed by the chord length up to the tiny elastic stretch, this splits into

- a direction condition: the rest acceleration g(x, y) is parallel to u_hat(x, y);
- a magnitude condition: T = m_A g . u_hat > 0, which fixes |I| and hence Res (Eq. 23).

The direction condition depends on neither Res, m_A nor B0; on an inextensible arc the
magnitude condition gives Res_implied = (B0^2 / m_A) F(x, y), with F a function of the
geometry alone. So one grid scan over the lower half plane per geometry (R0, GM, L, the
quadratic EMF term) finds the cells where the direction condition changes sign, with the
range of log F over each: a cell holds an equilibrium of a total resistance Res when
log(Res m_A / B0^2) lies in that range. Each such cell (one per cluster of neighbours) is
polished by damped Newton on the exact elastic model
(:func:`edt_tether.model.kernels.polish_rest_point`). The scan is cached, so that the
equilibria of a dispersed mass, field or resistance take a fraction of a millisecond to
find, by the same procedure for every caller: ``edt equilibria``, ``edt simulate``, the
nodes' run plan and every case of a campaign.

On B's own orbit circle R_A = R0 (x_A = -y_A^2 / (2 R0)) both the EMF (Eq. 14 is
proportional to R_A^2 - R0^2) and the gravity-minus-centrifugal force vanish, so the residual
of Eq. (22) tends to zero there with a slack, zero-current tether: a continuum of degenerate
co-orbital "equilibria" along e_theta. Roots with |I| below ``DEGENERATE_CURRENT_A`` are
those points and are not reported (docs/model.md explains them).
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from edt_tether.model import kernels
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError, TetherModelError
from edt_tether.model.linearization import Linearization, linearize
from edt_tether.model.parameters import TetherParameters

#: Roots of Eq. (22) with less current than this (A) are the degenerate co-orbital points.
DEGENERATE_CURRENT_A = 1.0e-4
#: A polished point counts as an equilibrium when its rest acceleration / w^2 is below this (m).
REST_TOLERANCE_M = 1.0e-6
#: Newton iterations of one polish.
POLISH_ITERATIONS = 40
#: Scan grid: chords (denser near the straight tether, where the high-resistance equilibria
#: sit) x angles over the lower half plane.
CHORD_POINTS = 401
ANGLE_POINTS = 721
#: The coarse grid of the scan takes every this-many-th line of the fine one.
_COARSENING = 4


@dataclass(frozen=True)
class Equilibrium:
    """One relative equilibrium of subsatellite A (its linearization is computed when asked)."""

    x_m: float
    y_m: float
    res_u_ohm: float
    res_total_ohm: float
    quadrant: int
    tension_n: float
    current_a: float
    alpha_rad: float
    params: TetherParameters = field(default_factory=TetherParameters, repr=False)

    @property
    def state(self) -> np.ndarray:
        """Z* = [x_A, 0, y_A, 0]."""
        return np.array([self.x_m, 0.0, self.y_m, 0.0])

    @cached_property
    def linearization(self) -> Linearization:
        """A, b of Eq. (29) at this equilibrium."""
        return linearize(TetherModel(self.params), [self.x_m, 0.0, self.y_m, 0.0], self.res_total_ohm)

    @property
    def unstable(self) -> bool:
        return bool(np.any(self.linearization.eigenvalues.real > 0.0))


class _Geometry(NamedTuple):
    orbit_radius_m: float
    gm_m3_s2: float
    tether_length_m: float
    include_quadratic_emf: bool


class _Cells(NamedTuple):
    """Scan cells that the zero line of the direction condition crosses, one row per cell."""

    x_m: np.ndarray
    """Centre of each cell (m)."""
    y_m: np.ndarray
    log_f_low: np.ndarray
    """Range of log F along the zero line across the cell (Res_implied = B0^2 / m_A * F),
    interpolated linearly on the cell's edges and widened by :data:`_INTERVAL_MARGIN`."""
    log_f_high: np.ndarray
    chord_low_m: np.ndarray
    """Bounds of the cell in chord (m) and angle (rad)."""
    chord_high_m: np.ndarray
    angle_low_rad: np.ndarray
    angle_high_rad: np.ndarray


#: Widening of a cell's log F range on both sides, as a fraction of its width: a root near a
#: cell's edge is then a candidate of both cells rather than of neither (the interpolation of
#: a curved zero line is not exact).
_INTERVAL_MARGIN = 0.5


def _inverse_sinc(ratio: np.ndarray) -> np.ndarray:
    """alpha in (0, pi) with sin(alpha)/alpha = ratio, ratio in (0, 1); Newton on a concave g."""
    alpha = np.full_like(ratio, math.pi)
    for _ in range(60):
        residual = np.sin(alpha) - ratio * alpha
        slope = np.cos(alpha) - ratio
        alpha = np.clip(alpha - residual / slope, 1e-9, math.pi)
    return alpha


def _conditions(geometry: _Geometry, chord: np.ndarray, angle: np.ndarray, alpha: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(direction condition, log F, sgn EMF) at points (chord, angle) of the inextensible arc
    of half-angle ``alpha`` (arrays of one shape)."""
    r0, gm, length, quadratic_emf = geometry
    omega = math.sqrt(gm / r0**3)
    cos_angle, sin_angle = np.cos(angle), np.sin(angle)
    x = chord * cos_angle
    y = chord * sin_angle
    emf_per_b0_omega = r0 * x + (0.5 if quadratic_emf else 0.0) * chord**2
    sign = np.where(emf_per_b0_omega > 0.0, 1.0, -1.0)
    sin_alpha, cos_alpha = np.sin(alpha), np.cos(alpha)
    u_x = cos_angle * cos_alpha - sign * sin_angle * sin_alpha
    u_y = sin_angle * cos_alpha + sign * cos_angle * sin_alpha
    radial = r0 + x
    spring = omega**2 - gm / (radial**2 + y**2) ** 1.5
    g_x = radial * spring
    g_y = y * spring
    direction = g_x * u_y - g_y * u_x
    # T = m_A g.u, |I| = 2 alpha T / (L B0), Res = |EMF| / |I| = (B0^2 / m_A) F
    with np.errstate(divide="ignore", invalid="ignore"):
        pull = g_x * u_x + g_y * u_y
        log_f = np.where(pull > 0.0, np.log(np.abs(emf_per_b0_omega) * omega * length / (2.0 * alpha * pull)),
                         np.inf)
    return direction, log_f, sign


#: Corners of cell (i, j) in order around it, as offsets.
_CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))


def _zero_line_range(direction: np.ndarray, log_f: np.ndarray, i: np.ndarray, j: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """For cells (i, j): the range of log F at the points where the direction condition's zero
    line crosses the cell's edges (linear interpolation); (inf, -inf) where it crosses none."""
    low = np.full(i.shape, np.inf)
    high = np.full(i.shape, -np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(4):
            (ai, aj), (bi, bj) = _CORNERS[k], _CORNERS[(k + 1) % 4]
            d_a, d_b = direction[i + ai, j + aj], direction[i + bi, j + bj]
            crosses = (d_a <= 0.0) != (d_b <= 0.0)
            t = np.where(crosses, d_a / (d_a - d_b), 0.0)
            f_a = log_f[i + ai, j + aj]
            f = f_a + t * (log_f[i + bi, j + bj] - f_a)
            low = np.where(crosses, np.minimum(low, f), low)
            high = np.where(crosses, np.maximum(high, f), high)
    return low, high


def _crossed_coarse_cells(direction: np.ndarray) -> np.ndarray:
    """Coarse cells whose corners do not all have one sign of the direction condition, and
    their neighbours (a zero line that enters and leaves a coarse cell through one edge is
    then still found on the fine grid)."""
    negative = direction <= 0.0
    corners = np.stack([negative[:-1, :-1], negative[1:, :-1], negative[:-1, 1:], negative[1:, 1:]])
    crossed = corners.any(axis=0) & ~corners.all(axis=0)
    grown = crossed.copy()
    grown[1:, :] |= crossed[:-1, :]
    grown[:-1, :] |= crossed[1:, :]
    grown[:, 1:] |= grown[:, :-1].copy()
    grown[:, :-1] |= grown[:, 1:].copy()
    return grown


#: Where the scan of a geometry is kept between processes (``EDT_CACHE_DIR``; ``none``: not kept).
CACHE_VARIABLE = "EDT_CACHE_DIR"


def _cache_file(geometry: _Geometry) -> Path | None:
    """The file of ``geometry``'s scan: named by a hash of the geometry, the grid and this
    module's source, so that a change of either never reads an old scan."""
    directory = os.environ.get(CACHE_VARIABLE)
    if directory is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        directory = os.path.join(base, "edt_tether")
    if directory.lower() == "none":
        return None
    try:
        source = Path(__file__).read_bytes()
    except OSError:
        return None
    key = hashlib.sha256(repr((tuple(geometry), CHORD_POINTS, ANGLE_POINTS, _COARSENING,
                               _INTERVAL_MARGIN)).encode() + source).hexdigest()[:32]
    return Path(directory) / f"equilibrium-scan-{key}.npy"


@functools.lru_cache(maxsize=16)
def _scan(geometry: _Geometry) -> _Cells:
    """:func:`_compute_scan`, kept in memory and on disk (~1 ms to read, ~30 ms to compute).

    The file is an optimisation only: one that cannot be read, written or parsed is ignored.
    """
    path = _cache_file(geometry)
    if path is not None:
        try:
            table = np.load(path, allow_pickle=False)
            if table.ndim == 2 and table.shape[0] == len(_Cells._fields):
                return _Cells(*table)
        except (OSError, ValueError):
            pass
    cells = _compute_scan(geometry)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            temporary = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npy")
            np.save(temporary, np.vstack(cells))
            os.replace(temporary, path)
        except OSError:
            pass
    return cells


def _compute_scan(geometry: _Geometry) -> _Cells:
    """The direction condition and log F on the scan grid, reduced to the cells its zero line
    crosses.

    Coarse to fine: the direction condition on every :data:`_COARSENING`-th grid line finds
    the coarse cells its zero line crosses; only those (and their neighbours) are evaluated on
    the fine grid. Cells where sgn I changes are left out: the direction condition jumps
    there, it does not vanish, and the points near EMF = 0 are degenerate anyway.
    """
    length = geometry.tether_length_m
    chord = length * (1.0 - np.geomspace(0.98, 1e-10, CHORD_POINTS))
    angle = np.linspace(-math.pi + 1e-6, -1e-6, ANGLE_POINTS)
    alpha = _inverse_sinc(chord / length)  # the inextensible arc depends on the chord only
    step = _COARSENING
    coarse_direction, _, _ = _conditions(geometry, chord[::step, None], angle[None, ::step],
                                         alpha[::step, None])
    coarse_i, coarse_j = np.nonzero(_crossed_coarse_cells(coarse_direction))
    offsets = np.arange(step + 1)
    point_i = (coarse_i[:, None, None] * step + offsets[None, :, None]).repeat(step + 1, axis=2).ravel()
    point_j = (coarse_j[:, None, None] * step + offsets[None, None, :]).repeat(step + 1, axis=1).ravel()
    needed = np.zeros((CHORD_POINTS, ANGLE_POINTS), dtype=bool)
    needed[point_i, point_j] = True
    pi, pj = np.nonzero(needed)
    # only the needed points are ever read
    direction = np.empty(needed.shape)
    log_f = np.empty(needed.shape)
    sign = np.empty(needed.shape)
    direction[pi, pj], log_f[pi, pj], sign[pi, pj] = _conditions(geometry, chord[pi], angle[pj], alpha[pi])
    cell_i = (coarse_i[:, None, None] * step + offsets[None, :-1, None]).repeat(step, axis=2).ravel()
    cell_j = (coarse_j[:, None, None] * step + offsets[None, None, :-1]).repeat(step, axis=1).ravel()
    low, high = _zero_line_range(direction, log_f, cell_i, cell_j)
    signs = np.stack([sign[cell_i + ai, cell_j + aj] for ai, aj in _CORNERS])
    keep = np.isfinite(low) & np.isfinite(high) & np.all(signs == signs[0], axis=0)
    i, j, low, high = cell_i[keep], cell_j[keep], low[keep], high[keep]
    order = np.lexsort((j, i))
    i, j, low, high = i[order], j[order], low[order], high[order]
    margin = _INTERVAL_MARGIN * (high - low)
    centre_chord = 0.5 * (chord[i] + chord[i + 1])
    centre_angle = 0.5 * (angle[j] + angle[j + 1])
    return _Cells(centre_chord * np.cos(centre_angle), centre_chord * np.sin(centre_angle),
                  low - margin, high + margin, chord[i], chord[i + 1], angle[j], angle[j + 1])


def _geometry(params: TetherParameters) -> _Geometry:
    return _Geometry(params.orbit_radius_m, params.gm_m3_s2, params.tether_length_m,
                     params.include_quadratic_emf)


def _in_cell(cells: _Cells, cell: int, equilibrium: Equilibrium) -> bool:
    chord = math.hypot(equilibrium.x_m, equilibrium.y_m)
    angle = math.atan2(equilibrium.y_m, equilibrium.x_m)
    return bool(cells.chord_low_m[cell] <= chord <= cells.chord_high_m[cell]
                and cells.angle_low_rad[cell] <= angle <= cells.angle_high_rad[cell])


def find_equilibria(res_u_ohm: float, params: TetherParameters | None = None,
                    quadrants: tuple[int, ...] = (3, 4), polisher: Any = None) -> list[Equilibrium]:
    """All relative equilibria for a control resistance ``res_u_ohm`` in the given quadrants.

    ``polisher`` is :func:`edt_tether.model.kernels.polish_rest_point` (default) or its
    compiled version (a campaign solves thousands of equilibria; both do the same arithmetic).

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
    cells = _scan(_geometry(params))
    log_f = math.log(res_total * params.subsatellite_mass_kg / params.field_tesla**2)
    chosen = np.nonzero((cells.log_f_low <= log_f) & (log_f <= cells.log_f_high))[0]
    # a quadrant's cells only: x > 0 is quadrant 4 (a root never lies far from its cell)
    if quadrants == (3,):
        chosen = chosen[cells.x_m[chosen] < 0.0]
    elif quadrants == (4,):
        chosen = chosen[cells.x_m[chosen] > 0.0]
    model = TetherModel(params)
    found: list[Equilibrium] = []
    for cell in chosen:
        if any(_in_cell(cells, cell, e) for e in found):
            continue  # a root already found from a neighbouring cell
        equilibrium = polish(model, res_u_ohm, res_total, float(cells.x_m[cell]), float(cells.y_m[cell]),
                             polisher)
        if equilibrium is None or equilibrium.quadrant not in quadrants:
            continue
        if all(math.hypot(e.x_m - equilibrium.x_m, e.y_m - equilibrium.y_m) > 1e-3 for e in found):
            found.append(equilibrium)
    return sorted(found, key=lambda e: (e.quadrant, -abs(e.x_m)))


def rest_point(model: TetherModel, res_total_ohm: float,
               guess_m: tuple[float, float]) -> tuple[float, float, float, float]:
    """A zero of the accelerations of Eqs. (30)-(31) at rest near ``guess_m``, by scipy's hybr.

    Returns ``(x_m, y_m, residual_x_m, residual_y_m)``: the point hybr stopped at and the
    accelerations there divided by w^2 (m). Where the model raises (straight tether, zero
    current) the residual is a large constant, which steers the solver back into the valid
    region. Unlike :func:`polish`, it slides onto the degenerate zero-current circle, which
    the analysis of Fig. 3 needs.
    """
    from scipy.optimize import root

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
           y_guess: float, polisher: Any = None) -> Equilibrium | None:
    """The equilibrium near a guess, or None (no convergence, y >= 0, or a degenerate point)."""
    x, y, residual_m, _, _ = (polisher or kernels.polish_rest_point)(model.constants, res_total, x_guess,
                                                                     y_guess, POLISH_ITERATIONS)
    x, y, residual_m = float(x), float(y), float(residual_m)
    if not residual_m <= REST_TOLERANCE_M or y >= 0.0:
        return None
    try:
        evaluation = model.evaluate(x, y, 0.0, 0.0, res_total)
    except TetherModelError:
        return None
    if abs(evaluation.current_a) < DEGENERATE_CURRENT_A:
        return None
    return Equilibrium(x, y, res_u_ohm, res_total, 4 if x > 0.0 else 3, evaluation.tension_n,
                       evaluation.current_a, evaluation.alpha_rad, model.params)


def equilibrium_in_quadrant(res_u_ohm: float, quadrant: int,
                            params: TetherParameters | None = None, polisher: Any = None) -> Equilibrium:
    """The equilibrium of the paper's family in one quadrant (the largest |x_A| if several).

    Raises
    ------
    ParameterError
        If no equilibrium exists for these arguments.
    """
    candidates = find_equilibria(res_u_ohm, params, (quadrant,), polisher)
    if not candidates:
        raise ParameterError(
            f"no relative equilibrium in quadrant {quadrant} for res_u_ohm = {res_u_ohm:g}")
    return max(candidates, key=lambda e: abs(e.x_m))
