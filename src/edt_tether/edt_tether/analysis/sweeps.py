"""Parameter sweeps of the reproduction: equilibrium families (Figs. 3-4), the degenerate
zero-current set, the internal-dynamics phase portraits (Fig. 7) and domain-of-attraction
checks of the linear law (Figs. 5-6).

Families are traced by natural-parameter continuation: each member is polished with scipy's
``root`` from a secant prediction through the two previous members, which costs a few ms,
instead of the core's grid search (about 0.5 s per call), which is only the fall-back.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from edt_tether.analysis.maneuvers import (
    Run,
    RunMetrics,
    RunRequest,
    ScenarioRunner,
    fig5_scenario,
)
from edt_tether.control.linear import PAPER_POLES_PER_S
from edt_tether.model import equilibria as core_equilibria
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import Equilibrium, equilibrium_in_quadrant, find_equilibria
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario

Tick = Callable[[], None]
Locate = Callable[[float, int, TetherParameters], Equilibrium]
"""(Res_u, quadrant, tether) -> equilibrium by grid search, e.g. :meth:`ScenarioRunner.equilibrium`."""

#: A continuation step that lands farther than this from its prediction is redone by the
#: core's grid search: it may have jumped to another branch (m).
MAX_CONTINUATION_JUMP_M = 500.0
#: Eigenvalues with a real part above this fraction of the largest |eigenvalue| count as
#: unstable; the spectrum of A comes in +-pairs, so exact zeros would otherwise be ambiguous.
EIGENVALUE_TOLERANCE = 1.0e-9


def solve_equilibrium_near(model: TetherModel, res_u_ohm: float, x_guess_m: float,
                           y_guess_m: float) -> Equilibrium | None:
    """Relative equilibrium (Eq. 22) nearest a guess, or None if the polish fails.

    ``res_u_ohm`` may be negative here (a total resistance below Res_i, i.e. a better
    conductor); the core's public search accepts Res_u >= 0 only.
    """
    res_total_ohm = res_u_ohm + model.inherent_resistance_ohm
    if not res_total_ohm > 0.0:
        return None
    # The core's polish: scipy root on Eqs. (30)-(31) at rest, then evaluate and linearize;
    # find_equilibria itself refuses Res_u < 0, which the sweeps need.
    return core_equilibria.polish(model, res_u_ohm, res_total_ohm, x_guess_m, y_guess_m)


# --- Equilibrium families (Fig. 4) -----------------------------------------------------------

@dataclass(frozen=True)
class FamilyMember:
    """One equilibrium of a family, with the value of the swept parameter."""

    value: float
    tether: TetherParameters
    equilibrium: Equilibrium

    @property
    def chord_angle_from_vertical_rad(self) -> float:
        """Angle between p_AB and the local vertical +-e_r (0 = radial tether)."""
        eq = self.equilibrium
        return math.atan2(abs(eq.y_m), abs(eq.x_m))

    @property
    def unstable_count(self) -> int:
        """Eigenvalues of A (Eq. 29) with a positive real part."""
        eigenvalues = self.equilibrium.linearization.eigenvalues
        return int(np.sum(eigenvalues.real > EIGENVALUE_TOLERANCE * np.max(np.abs(eigenvalues))))


@dataclass
class EquilibriumFamily:
    """Equilibria along one parameter (Res_u or m_A) in one quadrant."""

    name: str
    parameter: str
    """``"res_u_ohm"``, ``"subsatellite_mass_kg"`` or ``"res_total_ohm"``."""
    quadrant: int
    members: list[FamilyMember]
    grid_fallbacks: int = 0
    """Members the continuation could not polish and the core's grid search found instead."""

    def values(self) -> np.ndarray:
        return np.array([m.value for m in self.members])

    def positions_m(self) -> np.ndarray:
        return np.array([[m.equilibrium.x_m, m.equilibrium.y_m] for m in self.members])


def trace_family(name: str, parameter: str, quadrant: int,
                 points: Sequence[tuple[float, TetherParameters, float]],
                 stop_when_lost: bool = False, locate: Locate = equilibrium_in_quadrant) -> EquilibriumFamily:
    """Continue an equilibrium family through ``points`` = (value, tether, Res_u) triples.

    The first member comes from the core's grid search (it must have Res_u >= 0). A member
    the polish cannot find is searched on the grid if Res_u >= 0; otherwise, or when
    ``stop_when_lost``, the family ends there (it has left its domain of existence).
    """
    family = EquilibriumFamily(name, parameter, quadrant, [])
    models: dict[TetherParameters, TetherModel] = {}
    for value, tether, res_u_ohm in points:
        model = models.setdefault(tether, TetherModel(tether))
        known = family.members[-2:]
        equilibrium = None
        # From the secant prediction, then from the last member: a poor guess can make the
        # polish slide onto the degenerate zero-current circle R_A = R0 (see Fig. 3).
        for guess in _guesses(known, value):
            equilibrium = solve_equilibrium_near(model, res_u_ohm, *guess)
            if equilibrium is not None and (
                    equilibrium.quadrant != quadrant
                    or math.dist(guess, (equilibrium.x_m, equilibrium.y_m)) > MAX_CONTINUATION_JUMP_M):
                equilibrium = None
            if equilibrium is not None:
                break
        if equilibrium is None:
            if (stop_when_lost and known) or res_u_ohm < 0.0:
                break
            equilibrium = locate(res_u_ohm, quadrant, tether)
            family.grid_fallbacks += bool(known)
        family.members.append(FamilyMember(value, tether, equilibrium))
    return family


def _guesses(known: list[FamilyMember], value: float) -> list[tuple[float, float]]:
    """Secant extrapolation in the swept value through the last two members, then the last."""
    if not known:
        return []
    last = known[-1].equilibrium
    guesses = [(last.x_m, last.y_m)]
    if len(known) == 2 and known[1].value != known[0].value:
        previous = known[0].equilibrium
        ratio = (value - known[1].value) / (known[1].value - known[0].value)
        guesses.insert(0, (last.x_m + ratio * (last.x_m - previous.x_m),
                           last.y_m + ratio * (last.y_m - previous.y_m)))
    return guesses


def res_u_family(res_u_values: Sequence[float], quadrant: int = 4, tether: TetherParameters | None = None,
                 locate: Locate = equilibrium_in_quadrant) -> EquilibriumFamily:
    """Fig. 4a: equilibria for Res_u over ``res_u_values`` at fixed m_A (default 30 kg)."""
    tether = tether if tether is not None else TetherParameters()
    return trace_family(f"Res_u family, q{quadrant}", "res_u_ohm", quadrant,
                        [(r, tether, r) for r in res_u_values], locate=locate)


def mass_family(masses_kg: Sequence[float], res_u_ohm: float = 0.0, quadrant: int = 4,
                tether: TetherParameters | None = None,
                locate: Locate = equilibrium_in_quadrant) -> EquilibriumFamily:
    """Fig. 4b: equilibria for m_A over ``masses_kg`` at fixed Res_u (default 0 ohm)."""
    tether = tether if tether is not None else TetherParameters()
    return trace_family(f"m_A family, q{quadrant}", "subsatellite_mass_kg", quadrant,
                        [(m, tether.with_changes(subsatellite_mass_kg=m), res_u_ohm) for m in masses_kg],
                        locate=locate)


@dataclass(frozen=True)
class FamilyStability:
    """Sec. III-IV checks over a whole family."""

    members: int
    min_unstable_count: int
    max_unstable_count: int
    min_largest_real_part_per_s: float
    """Smallest (over the family) of the largest Re(eigenvalue) of A (1/s)."""
    all_controllable: bool
    min_controllability_margin: float
    closer_to_vertical: bool
    """The chord turns monotonically toward the vertical as the parameter grows."""
    straighter: bool
    """The arc half-angle alpha decreases monotonically as the parameter grows."""


def family_stability(family: EquilibriumFamily) -> FamilyStability:
    members = family.members
    linearizations = [m.equilibrium.linearization for m in members]
    counts = [m.unstable_count for m in members]
    angles = np.array([m.chord_angle_from_vertical_rad for m in members])
    alphas = np.array([m.equilibrium.alpha_rad for m in members])
    return FamilyStability(
        members=len(members), min_unstable_count=min(counts), max_unstable_count=max(counts),
        min_largest_real_part_per_s=float(min(np.max(lin.eigenvalues.real) for lin in linearizations)),
        all_controllable=all(lin.controllable for lin in linearizations),
        min_controllability_margin=float(min(lin.controllability_margin for lin in linearizations)),
        closer_to_vertical=bool(np.all(np.diff(angles) < 0.0)),
        straighter=bool(np.all(np.diff(alphas) < 0.0)),
    )


def quadrant_asymmetry_m(family_q3: EquilibriumFamily, family_q4: EquilibriumFamily) -> float:
    """Largest distance between a q4 equilibrium and the mirror (x -> -x) of its q3 twin (m)."""
    pairs = zip(family_q3.members, family_q4.members, strict=True)
    return max(math.hypot(a.equilibrium.x_m + b.equilibrium.x_m, a.equilibrium.y_m - b.equilibrium.y_m)
               for a, b in pairs)


def family_grids(quick: bool) -> tuple[np.ndarray, np.ndarray]:
    """Res_u values of Fig. 4a (ohm) and m_A values of Fig. 4b (kg)."""
    step_ohm, step_kg = (10.0, 15.0) if quick else (2.0, 5.0)
    return np.arange(0.0, 300.0 + 1e-9, step_ohm), np.arange(30.0, 300.0 + 1e-9, step_kg)


# --- Fig. 3 and the degenerate zero-current set ------------------------------------------------

def distance_to_orbit_circle_m(tether: TetherParameters, x_m: float, y_m: float) -> float:
    """R_A - R0: signed distance of A from B's orbit circle (m); the EMF of Eq. (14) is
    B0 w (R_A^2 - R0^2) / 2, so it vanishes exactly on this circle."""
    return math.hypot(tether.orbit_radius_m + x_m, y_m) - tether.orbit_radius_m


@dataclass(frozen=True)
class Landing:
    """Where scipy's ``root`` (MINPACK hybrd, like MATLAB's fsolve) ends from one guess."""

    guess_m: tuple[float, float]
    position_m: tuple[float, float]
    distance_to_circle_m: float
    residual_m_s2: float
    """|Eq. (22) residual| there: the acceleration of A at rest (m/s^2)."""
    current_a: float


@dataclass(frozen=True)
class DegenerateSetCheck:
    """Eq. (22) on the circle R_A = R0, where EMF and gravity-minus-centrifugal both vanish."""

    tether: TetherParameters
    res_u_ohm: float
    thresholds_a: tuple[float, ...]
    max_residual_m_s2: tuple[float, ...]
    """Largest |Eq. 22 residual| over the circle points where |I| equals the threshold."""
    max_tension_n: tuple[float, ...]
    landings: tuple[Landing, ...]
    residual_per_current_m_s2_a: float
    """Fitted slope residual / |I|: the residual vanishes linearly with the current."""


#: Guesses near e_theta for the fsolve-style landing test (x, y in m).
E_THETA_GUESSES_M = ((0.0, -4500.0), (150.0, -4000.0), (-150.0, -3500.0), (300.0, -2500.0),
                     (-300.0, -1500.0), (500.0, -4700.0))


def degenerate_set_check(tether: TetherParameters, res_u_ohm: float,
                         thresholds_a: Sequence[float] = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8),
                         circle_points: int = 40) -> DegenerateSetCheck:
    """Residual of Eq. (22) next to the circle R_A = R0 as the current threshold goes to 0.

    For each threshold I_min, A is placed on the circle of radius R_A with
    B0 w (R_A^2 - R0^2) / 2 = +-I_min Res (just inside and outside B's orbit), at chords
    0.04 L ... 0.98 L, and the rest acceleration of Eqs. (30)-(31) is evaluated with the exact
    arc model. Then ``root`` is started from points near e_theta with no current threshold.
    """
    model = TetherModel(tether.with_changes(min_current_a=0.0))
    r0 = tether.orbit_radius_m
    res_total = res_u_ohm + tether.inherent_resistance_ohm
    b0_omega = tether.field_tesla * tether.orbital_rate_rad_s
    chords = tether.tether_length_m * np.linspace(0.04, 0.98, circle_points)
    residuals, tensions = [], []
    for threshold in thresholds_a:
        worst_residual = worst_tension = 0.0
        for side in (1.0, -1.0):
            radius2 = r0**2 + side * 2.0 * threshold * res_total / b0_omega
            for chord in map(float, chords):
                # Intersection of |p_AB| = chord with the circle R_A^2 = radius2, y < 0.
                x = (radius2 - r0**2 - chord**2) / (2.0 * r0)
                y = -math.sqrt(chord**2 - x * x)
                evaluation = model.evaluate(x, y, 0.0, 0.0, res_total)
                acceleration = math.hypot(evaluation.x_ddot_m_s2, evaluation.y_ddot_m_s2)
                worst_residual = max(worst_residual, acceleration)
                worst_tension = max(worst_tension, evaluation.tension_n)
        residuals.append(worst_residual)
        tensions.append(worst_tension)
    slope = float(np.polyfit(np.asarray(thresholds_a), np.asarray(residuals), 1)[0])
    landings = tuple(_land(model, tether, res_total, guess) for guess in E_THETA_GUESSES_M)
    return DegenerateSetCheck(tether, res_u_ohm, tuple(thresholds_a), tuple(residuals), tuple(tensions),
                              landings, slope)


def _land(model: TetherModel, tether: TetherParameters, res_total: float,
          guess: tuple[float, float]) -> Landing:
    # Residual from Eqs. (30)-(31) directly: a full evaluate() divides by the load, which is
    # exactly zero on the circle.
    x, y, rest_x, rest_y = core_equilibria.rest_point(model, res_total, guess)
    scale = tether.orbital_rate_rad_s**2
    return Landing(guess, (x, y), distance_to_orbit_circle_m(tether, x, y),
                   scale * math.hypot(rest_x, rest_y), model.emf(x, y) / res_total)


@dataclass
class FamilyEnd:
    """The low-resistance end of the Res_u family, next to the co-orbital semicircle."""

    tether: TetherParameters
    res_total_limit_ohm: float
    """Analytic end Res_min = B0^2 R0 L / (3 pi m_A w) (see :func:`family_end_limit_ohm`)."""
    semicircle_chord_m: float
    """2 L / pi: chord of a semicircular tether."""
    family: EquilibriumFamily
    """Continuation in Res_total from Res_i (Res_u = 0) down toward the limit."""


def family_end_limit_ohm(tether: TetherParameters) -> float:
    """Total resistance at which the equilibrium family ends on B's orbit circle.

    Near the circle, with A a distance delta outside it, the EMF (Eq. 14) is B0 w R0 delta and
    the rest acceleration gravity-minus-centrifugal is 3 w^2 delta along e_r. Balancing that
    radial pull needs the tether tangent at A to be radial, i.e. a semicircle (alpha = pi/2)
    across e_theta, whose tension at vanishing load is T = |I| B0 L / pi (Eqs. 11, 20).
    T = m_A 3 w^2 delta then fixes Res = EMF / |I| = B0^2 R0 L / (3 pi m_A w), independent
    of delta: the family reaches the circle (I -> 0) at this resistance.
    """
    return (tether.field_tesla**2 * tether.orbit_radius_m * tether.tether_length_m
            / (3.0 * math.pi * tether.subsatellite_mass_kg * tether.orbital_rate_rad_s))


def family_end(tether: TetherParameters | None = None, quadrant: int = 4, halvings: int = 14) -> FamilyEnd:
    """Continue the Res_u family from Res_u = 0 to total resistances below Res_i.

    The gap to the analytic limit is halved at every step, so the members approach it
    geometrically; the continuation stops where the family no longer exists.
    """
    tether = tether if tether is not None else TetherParameters()
    res_i = tether.inherent_resistance_ohm
    limit = family_end_limit_ohm(tether)
    gap = res_i - limit
    if gap <= 0.0:
        raise ParameterError(f"the family end ({limit:.3g} ohm) is above Res_i: Res_u = 0 has no equilibrium")
    totals = [limit + gap * 0.5**k for k in range(halvings + 1)]
    family = trace_family("family end", "res_total_ohm", quadrant,
                          [(total, tether, total - res_i) for total in totals], stop_when_lost=True)
    return FamilyEnd(tether, limit, 2.0 * tether.tether_length_m / math.pi, family)


@dataclass
class Fig3Result:
    """Fig. 3: m_A = 100 kg, Res_u = 50 ohm."""

    tether: TetherParameters
    res_u_ohm: float
    equilibria: list[Equilibrium]
    degenerate: DegenerateSetCheck


def fig3(tether: TetherParameters | None = None, res_u_ohm: float = 50.0) -> Fig3Result:
    tether = tether if tether is not None else TetherParameters(subsatellite_mass_kg=100.0)
    return Fig3Result(tether, res_u_ohm, find_equilibria(res_u_ohm, tether),
                      degenerate_set_check(tether, res_u_ohm))


# --- Model variants ----------------------------------------------------------------------------

@dataclass(frozen=True)
class VariantShift:
    """Shift of one equilibrium when a model choice changes."""

    res_u_ohm: float
    base: Equilibrium
    variant: Equilibrium | None

    @property
    def shift_m(self) -> float:
        if self.variant is None:
            return math.nan
        return math.hypot(self.variant.x_m - self.base.x_m, self.variant.y_m - self.base.y_m)


def variant_shifts(base: Sequence[Equilibrium], tether: TetherParameters) -> list[VariantShift]:
    """Polish each base equilibrium again with another parameter set."""
    model = TetherModel(tether)
    return [VariantShift(eq.res_u_ohm, eq, solve_equilibrium_near(model, eq.res_u_ohm, eq.x_m, eq.y_m))
            for eq in base]


# --- Fig. 7: internal dynamics ------------------------------------------------------------------

#: x_A counts as held at x_A* (so y_A follows the internal dynamics of Eq. 37) while
#: |x_A - x_A*| stays below this (m).
X_HOLD_TOLERANCE_M = 25.0
#: Res_u of the paper's phase plots xA10 ... xA90 (Fig. 7), plus 110 ohm.
FIG7_RES_U_OHM = (10.0, 30.0, 50.0, 70.0, 90.0, 110.0)
#: Farthest initial offset of Fig. 7 from y_A* (m).
FIG7_MAX_OFFSET_M = 660.0
#: Quadrant of the phase plots: that of the Figs. 8-9 maneuvers they explain.
FIG7_QUADRANT = 3


@dataclass
class PhaseTrajectory:
    """One phase trajectory (y_A - y_A*, y_A_dot) started at (offset, 0)."""

    offset_m: float
    y_rel_m: np.ndarray
    y_dot_m_s: np.ndarray
    stable: bool
    reason: str
    """Why it is not stable ("" if stable)."""
    never_clamped: bool = False
    """Every command had Res_u >= 0: the run is the same with or without the Res_u >= 0 clamp."""


@dataclass
class PhasePortrait:
    """Fig. 7 panel: internal dynamics with the FL law holding x_A = x_A*."""

    res_u_ohm: float
    equilibrium: Equilibrium
    clamped: bool
    """True: Res_u >= 0 (a real potentiometer); False: negative Res_u allowed."""
    trajectories: list[PhaseTrajectory]
    straight_perturbation_m: float
    """sqrt(L^2 - x*^2) - |y*|: decrease of y_A that makes the tether straight at x_A = x_A*."""

    def contiguous_stable(self) -> list[PhaseTrajectory]:
        """Stable trajectories of each sign out to the first unstable offset."""
        kept = []
        for sign in (-1.0, 1.0):
            side = sorted((t for t in self.trajectories if t.offset_m * sign > 0.0),
                          key=lambda t: abs(t.offset_m))
            for trajectory in side:
                if not trajectory.stable:
                    break
                kept.append(trajectory)
        return kept

    def reach_m(self) -> tuple[float, float]:
        """(distance along decreasing y_A, along increasing y_A) of the outermost stable
        trajectories from (y_A*, 0) (m); (0, 0) if none is stable."""
        stable = self.contiguous_stable()
        if not stable:
            return 0.0, 0.0
        return (float(-min(t.y_rel_m.min() for t in stable)), float(max(t.y_rel_m.max() for t in stable)))

    def width_m(self) -> float:
        """Width on the y_A axis of the stable periodic region (m)."""
        return float(sum(self.reach_m()))

    def max_stable_offset_m(self) -> tuple[float, float]:
        """Largest stable initial offset below and above y_A* (m, both >= 0)."""
        stable = self.contiguous_stable()
        below = [-t.offset_m for t in stable if t.offset_m < 0.0]
        above = [t.offset_m for t in stable if t.offset_m > 0.0]
        return max(below, default=0.0), max(above, default=0.0)


def fig7_offsets(quick: bool) -> np.ndarray:
    step = 220.0 if quick else 60.0
    positive = np.arange(step, FIG7_MAX_OFFSET_M + 1e-9, step)
    return np.concatenate([-positive[::-1], positive])


def fig7_duration_s(quick: bool) -> float:
    """Simulated time per trajectory: about 5 (quick) or 15 oscillation periods of y_A."""
    return 10000.0 if quick else 30000.0


def phase_portrait(runner: ScenarioRunner, res_u_ohm: float, offsets_m: Sequence[float],
                   duration_s: float, clamped: bool = True, quadrant: int = FIG7_QUADRANT,
                   tick: Tick | None = None, reuse: PhasePortrait | None = None) -> PhasePortrait:
    """Trajectories of the internal dynamics (Eqs. 37-38) with x_A held at x_A*.

    A trajectory is stable when the run ends without a model event, the FL law kept its
    authority (T > 0) and, if ``clamped``, never needed Res_u < 0, and x_A stayed within
    ``X_HOLD_TOLERANCE_M`` of x_A*.

    ``reuse``: a portrait of the same panel with the other clamp setting; its trajectories that
    never reached the clamp are identical run for run, so they are taken over instead of rerun.
    """
    known = {t.offset_m: t for t in reuse.trajectories if t.never_clamped} if reuse is not None else {}
    base = Scenario(controller="fl", from_res_u_ohm=res_u_ohm, to_res_u_ohm=res_u_ohm, quadrant=quadrant,
                    maneuver_time_s=duration_s, duration_s=duration_s)
    offsets = [float(offset) for offset in offsets_m]
    missing = [offset for offset in offsets if offset not in known]
    runs = dict(zip(missing, runner.run_many(
        [RunRequest(f"xA{res_u_ohm:g} {offset:+g} m", replace(base, initial_offset_m=(0.0, offset)),
                    pass_through=not clamped) for offset in missing]), strict=True))
    trajectories = []
    for offset in offsets:
        if offset in known:
            trajectories.append(known[offset])
        else:
            trajectories.append(phase_trajectory(runs[offset], offset, clamped))
        if tick is not None:
            tick()
    equilibrium = runner.equilibrium(res_u_ohm, quadrant, base.tether)
    length = base.tether.tether_length_m
    straight = math.sqrt(max(length**2 - equilibrium.x_m**2, 0.0)) - abs(equilibrium.y_m)
    return PhasePortrait(res_u_ohm, equilibrium, clamped, trajectories, straight)


def phase_trajectory(run: Run, offset_m: float, clamped: bool) -> PhaseTrajectory:
    """One Fig. 7 trajectory from its run."""
    states = run.states
    equilibrium = run.result.setup.target
    x_error_m = float(np.max(np.abs(states[:, 0] - equilibrium.x_m))) if len(states) else math.inf
    reason = _instability_reason(run.metrics, run.result.authority_lost_count, clamped, x_error_m)
    res_i = run.result.setup.model.inherent_resistance_ohm
    never_clamped = bool(len(states) and run.metrics.res_total_commanded_min_ohm >= res_i)
    return PhaseTrajectory(offset_m, states[:, 2] - equilibrium.y_m, states[:, 3], reason == "", reason,
                           never_clamped)


def _instability_reason(metrics: RunMetrics, authority_lost: int, clamped: bool, x_error_m: float) -> str:
    if not metrics.ok:
        return metrics.failure or "model event"
    if authority_lost:
        return f"FL law lost authority (T <= 0) {authority_lost} times"
    if clamped and not metrics.res_u_feasible:
        return f"needed Res_u < 0 (min commanded Res {metrics.res_total_commanded_min_ohm:.2f} ohm < Res_i)"
    if x_error_m > X_HOLD_TOLERANCE_M:
        return f"x_A not held (|x - x*| up to {x_error_m:.0f} m)"
    return ""


def fig7(runner: ScenarioRunner, quick: bool, tick: Tick | None = None,
         clamped_values: Sequence[bool] = (True, False)) -> dict[bool, list[PhasePortrait]]:
    """All Fig. 7 panels, with Res_u clamped to >= 0 and (for comparison) unclamped."""
    offsets = fig7_offsets(quick)
    duration = fig7_duration_s(quick)
    portraits: dict[bool, list[PhasePortrait]] = {}
    for clamped in clamped_values:
        others = portraits.get(not clamped, [None] * len(FIG7_RES_U_OHM))
        portraits[clamped] = [phase_portrait(runner, r, offsets, duration, clamped, tick=tick, reuse=other)
                              for r, other in zip(FIG7_RES_U_OHM, others, strict=True)]
    return portraits


def fig7_run_count(quick: bool) -> int:
    return 2 * len(FIG7_RES_U_OHM) * len(fig7_offsets(quick))


# --- Linear law: pole sets for the Fig. 5 maneuver, domains of attraction -----------------------

@dataclass(frozen=True)
class PoleTrial:
    """The Fig. 5 maneuver (10 -> 50 ohm, q4) with one closed-loop pole set."""

    pattern: str
    poles_per_s: tuple[float, ...]
    res_total_at_start_ohm: float
    """Commanded Res_u + Res_i at t = 0 (ohm)."""
    metrics: RunMetrics

    @property
    def works(self) -> bool:
        """Settles on the target with Res_u >= 0 commanded throughout."""
        return self.metrics.settled and self.metrics.res_u_feasible


#: Relative spreads of the searched real pole sets (fastest pole = 1).
POLE_PATTERNS: dict[str, tuple[float, ...]] = {
    "paper spread (1, 0.8, 0.6, 0.4)": (1.0, 0.8, 0.6, 0.4),
    "narrow (1, 0.9, 0.8, 0.7)": (1.0, 0.9, 0.8, 0.7),
    "wide (1, 0.5, 0.25, 0.125)": (1.0, 0.5, 0.25, 0.125),
}


def pole_search_sets(quick: bool) -> list[tuple[str, tuple[float, ...]]]:
    """(pattern name, poles) of the modest Fig. 5 pole search.

    The paper's set scaled by several factors, and two other spreads at several speeds.
    """
    scales = (1.0, 1.5) if quick else (0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0)
    fastest = (2.5e-3,) if quick else (1.5e-3, 2.5e-3, 4.0e-3, 6.0e-3, 1.0e-2)
    sets = [(f"paper x {s:g}", tuple(s * p for p in PAPER_POLES_PER_S)) for s in scales]
    for name, spread in list(POLE_PATTERNS.items())[1:]:
        sets += [(name, tuple(-f * r for r in spread)) for f in fastest]
    return sets


def pole_search(runner: ScenarioRunner, quick: bool, tick: Tick | None = None) -> list[PoleTrial]:
    """Which pole sets make the Fig. 5 maneuver work with Res_u >= 0 throughout."""
    sets = pole_search_sets(quick)
    runs = runner.run_many([RunRequest(pattern, fig5_scenario(poles_per_s=poles)) for pattern, poles in sets])
    trials = []
    for (pattern, poles), run in zip(sets, runs, strict=True):
        trials.append(PoleTrial(pattern, poles, float(run.res_total_commanded_ohm[0]), run.metrics))
        if tick is not None:
            tick()
    return trials


@dataclass(frozen=True)
class AttractionCheck:
    """Largest initial e_r offset from which the linear law settles (paper's poles, q4)."""

    res_u_ohm: float
    equilibrium: Equilibrium
    tried_offsets_m: tuple[float, ...]
    settled_offset_m: float
    """Largest tried |offset| such that both signs and all smaller ones settled (0 if none)."""
    feasible_offset_m: float
    """The same, also requiring Res_u >= 0 throughout."""


def attraction_offsets(quick: bool) -> tuple[float, ...]:
    return (10.0, 300.0) if quick else (1.0, 10.0, 100.0, 300.0, 1000.0)


def attraction_res_u(quick: bool) -> tuple[float, ...]:
    return (10.0, 50.0, 120.0) if quick else (10.0, 30.0, 50.0, 70.0, 90.0, 120.0, 200.0, 300.0)


def largest_settled_offset(runner: ScenarioRunner, res_u_ohm: float, offsets_m: Sequence[float],
                           duration_s: float, poles_per_s: Sequence[float] = PAPER_POLES_PER_S,
                           quadrant: int = 4, tick: Tick | None = None) -> tuple[float, float]:
    """(settled, feasible): the largest e_r offset from which the linear law settles (m).

    Offsets are tried in increasing order, each with both signs; the search stops at the first
    offset where one sign does not settle. ``feasible`` also requires Res_u >= 0 commanded
    throughout, for that and every smaller offset.
    """
    ordered = sorted(offsets_m)
    requests = [RunRequest("attraction", Scenario(
        controller="linear", from_res_u_ohm=res_u_ohm, to_res_u_ohm=res_u_ohm, quadrant=quadrant,
        initial_offset_m=(sign * offset, 0.0), duration_s=duration_s, poles_per_s=tuple(poles_per_s)))
        for offset in ordered for sign in (1.0, -1.0)]
    runs = runner.run_many(requests)
    settled = feasible = 0.0
    feasible_so_far = True
    for position, offset in enumerate(ordered):
        metrics = [run.metrics for run in runs[2 * position: 2 * position + 2]]
        if tick is not None:
            tick()
            tick()
        if not all(m.settled for m in metrics):
            break
        settled = offset
        feasible_so_far = feasible_so_far and all(m.res_u_feasible for m in metrics)
        feasible = offset if feasible_so_far else feasible
    return settled, feasible


def attraction_duration_s(quick: bool) -> float:
    return 20000.0 if quick else 60000.0


def attraction_checks(runner: ScenarioRunner, quick: bool, tick: Tick | None = None) -> list[AttractionCheck]:
    """Domain of attraction of the linear law along e_r, per equilibrium (Sec. IV)."""
    checks = []
    for res_u in attraction_res_u(quick):
        settled, feasible = largest_settled_offset(runner, res_u, attraction_offsets(quick),
                                                   attraction_duration_s(quick), tick=tick)
        checks.append(AttractionCheck(res_u, runner.equilibrium(res_u, 4, TetherParameters()),
                                      attraction_offsets(quick), settled, feasible))
    return checks


def attraction_run_bound(quick: bool) -> int:
    """Upper bound of the runs :func:`attraction_checks` makes (for the progress bar)."""
    return 2 * len(attraction_offsets(quick)) * len(attraction_res_u(quick))


@dataclass(frozen=True)
class PoleScaleCheck:
    """Domain of attraction of the linear law for the paper's poles scaled by ``scale``."""

    res_u_ohm: float
    scale: float
    settled_offset_m: float
    feasible_offset_m: float


#: Equilibrium of the pole-distance check: Res_u = 10 ohm, q4 (the start of Fig. 5).
POLE_SCALE_RES_U_OHM = 10.0


def pole_scales(quick: bool) -> tuple[float, ...]:
    return (1.0, 4.0) if quick else (0.5, 1.0, 2.0, 4.0)


def pole_scale_checks(runner: ScenarioRunner, quick: bool, tick: Tick | None = None) -> list[PoleScaleCheck]:
    """Sec. IV: "if the poles are chosen far off from the origin, the domain of attraction ...
    is much smaller": the largest settled e_r offset for the paper's poles times each scale."""
    checks = []
    for scale in pole_scales(quick):
        poles = tuple(scale * p for p in PAPER_POLES_PER_S)
        settled, feasible = largest_settled_offset(runner, POLE_SCALE_RES_U_OHM, attraction_offsets(quick),
                                                   attraction_duration_s(quick), poles, tick=tick)
        checks.append(PoleScaleCheck(POLE_SCALE_RES_U_OHM, scale, settled, feasible))
    return checks


def pole_scale_run_bound(quick: bool) -> int:
    return 2 * len(attraction_offsets(quick)) * len(pole_scales(quick))
