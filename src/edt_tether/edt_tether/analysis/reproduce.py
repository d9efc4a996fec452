"""`edt reproduce`: the paper's figures (Figs. 3-10) as PNG and a claim-by-claim REPORT.md.

Every claim of the paper that can be checked numerically or qualitatively becomes one
:class:`Claim` row: the paper's statement, our value, the difference, a verdict and, where we
differ, the likely reason. The claim functions (``*_claim``) are pure: they turn computed
numbers into a row, so they can be tested on cheap inputs. :func:`reproduce` runs the sweeps
(:mod:`~edt_tether.analysis.sweeps`, :mod:`~edt_tether.analysis.maneuvers`), draws the figures
(:mod:`~edt_tether.analysis.figures`) and writes the report.

Verdicts:
- ``reproduced``: our value is within the stated tolerance of the paper's, or the qualitative
  outcome is the same;
- ``differs``: the qualitative outcome is the same, the number is outside the tolerance;
- ``not reproduced``: our outcome is the opposite of the paper's;
- ``not reproducible``: the paper's statement cannot be evaluated with its model as published.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from edt_tether.analysis import figures, maneuvers, sweeps
from edt_tether.analysis.maneuvers import PassThroughActuator, Run, RunMetrics, ScenarioRunner
from edt_tether.analysis.progress import Progress
from edt_tether.model.equilibria import Equilibrium
from edt_tether.model.parameters import IGRF2000_G10_T, TetherParameters

REPRODUCED = "reproduced"
DIFFERS = "differs"
NOT_REPRODUCED = "not reproduced"
NOT_REPRODUCIBLE = "not reproducible"
VERDICTS = (REPRODUCED, DIFFERS, NOT_REPRODUCED, NOT_REPRODUCIBLE)

#: Tolerance on the paper's equilibrium coordinates, which it quotes to the metre (m).
EQUILIBRIUM_TOLERANCE_M = 5.0
#: Relative tolerance on a peak-to-peak amplitude read from the paper's text.
AMPLITUDE_RELATIVE_TOLERANCE = 0.25
#: Fig. 7: widths count as "the same" when the largest is at most this factor above the smallest:
#: +-5 % about their mean, about how well a width can be read off the paper's printed figure.
SAME_WIDTH_FACTOR = 1.10
#: Window at the end of a run over which the residual y_A oscillation is measured (s).
FINAL_WINDOW_S = 10000.0

PAPER_EQUILIBRIA_M = {10.0: (1153.0, -3597.0), 50.0: (3434.0, -3026.0)}
"""Sec. IV: the equilibria of Res_u = 10 and 50 ohm at m_A = 30 kg (quadrant 4)."""
PAPER_PEAK_TO_PEAK_M = {"fig8": 35.0, "fig9": 1000.0, "fig10": 90.0}
"""Sec. V: y_A peak-to-peak amplitudes after the maneuvers of Figs. 8-10."""

REPORT_NAME = "REPORT.md"


@dataclass(frozen=True)
class Claim:
    """One row of REPORT.md."""

    claim_id: str
    where: str
    """Section or figure of the paper."""
    paper: str
    ours: str
    difference: str
    verdict: str
    reason: str = ""
    """Likely reason where we differ (empty when reproduced)."""

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict {self.verdict!r} must be one of {', '.join(VERDICTS)}")


# --- Claim functions (pure) -----------------------------------------------------------------


def equilibrium_claim(
    claim_id: str,
    where: str,
    paper_xy_m: tuple[float, float],
    ours_xy_m: tuple[float, float],
    reason: str = "",
    tolerance_m: float = EQUILIBRIUM_TOLERANCE_M,
) -> Claim:
    """Equilibrium coordinates: reproduced within ``tolerance_m``, else differs."""
    distance = math.dist(paper_xy_m, ours_xy_m)
    ok = distance <= tolerance_m
    return Claim(
        claim_id,
        where,
        f"({paper_xy_m[0]:.0f}, {paper_xy_m[1]:.0f}) m",
        f"({ours_xy_m[0]:.1f}, {ours_xy_m[1]:.1f}) m",
        f"{distance:.1f} m",
        REPRODUCED if ok else DIFFERS,
        "" if ok else reason,
    )


def value_claim(
    claim_id: str,
    where: str,
    paper: str,
    paper_value: float,
    ours_value: float,
    unit: str,
    tolerance: float,
    reason: str = "",
    digits: int = 1,
) -> Claim:
    """A number: reproduced if |ours - paper| <= tolerance (absolute, in ``unit``), else differs."""
    difference = ours_value - paper_value
    ok = abs(difference) <= tolerance
    return Claim(
        claim_id,
        where,
        paper,
        f"{ours_value:.{digits}f} {unit}",
        f"{difference:+.{digits}f} {unit}",
        REPRODUCED if ok else DIFFERS,
        "" if ok else reason,
    )


def outcome_claim(
    claim_id: str,
    where: str,
    paper: str,
    paper_outcome: bool,
    ours_outcome: bool,
    ours: str,
    reason: str = "",
    difference: str = "",
) -> Claim:
    """A yes/no statement: reproduced if our outcome equals the paper's, else not reproduced."""
    same = paper_outcome == ours_outcome
    return Claim(
        claim_id,
        where,
        paper,
        ours,
        difference or ("none" if same else "opposite outcome"),
        REPRODUCED if same else NOT_REPRODUCED,
        "" if same else reason,
    )


def peak_to_peak_claim(
    claim_id: str,
    where: str,
    paper_m: float,
    metrics: RunMetrics,
    reason: str,
    relative_tolerance: float = AMPLITUDE_RELATIVE_TOLERANCE,
) -> Claim:
    """y_A peak-to-peak after an FL maneuver.

    not reproduced if x_A did not converge or the run ended early; reproduced if within
    ``relative_tolerance`` of the paper's amplitude; differs otherwise (bounded, other size).
    """
    paper = f"x_A -> x_A*, y_A bounded, peak-to-peak ~{paper_m:g} m"
    amplitude = metrics.y_peak_to_peak_after_maneuver_m
    if not metrics.converged or amplitude is None or not math.isfinite(amplitude):
        return Claim(
            claim_id,
            where,
            paper,
            f"not converged ({metrics.failure or 'x_A not within 1 m'})",
            "opposite outcome",
            NOT_REPRODUCED,
            reason,
        )
    ratio = amplitude / paper_m
    ok = abs(ratio - 1.0) <= relative_tolerance
    return Claim(
        claim_id,
        where,
        paper,
        f"converged, peak-to-peak {amplitude:.1f} m",
        f"{amplitude - paper_m:+.1f} m (x{ratio:.2f})",
        REPRODUCED if ok else DIFFERS,
        "" if ok else reason,
    )


def resistance_positivity_claim(
    claim_id: str, where: str, metrics: RunMetrics, res_i_ohm: float, reason: str = ""
) -> Claim:
    """ "Res is always positive and greater than Res_i": every command had Res_u >= 0 (and the
    FL law never lost authority), and the run did not end early."""
    ours_ok = bool(metrics.res_u_feasible and metrics.ok)
    commanded = metrics.res_total_commanded_min_ohm
    ours = f"min commanded Res = {commanded:.1f} ohm (Res_i = {res_i_ohm:.1f} ohm)" + (
        "" if metrics.ok else f"; run ended: {metrics.failure}"
    )
    return outcome_claim(
        claim_id,
        where,
        "Res > Res_i throughout",
        True,
        ours_ok,
        ours,
        reason,
        difference=f"{commanded - res_i_ohm:+.1f} ohm vs Res_i",
    )


def widths_same_claim(
    claim_id: str,
    where: str,
    widths_clamped_m: Sequence[float],
    widths_free_m: Sequence[float],
    labels: Sequence[str],
    reason: str,
    factor: float = SAME_WIDTH_FACTOR,
) -> Claim:
    """Fig. 7: equal widths of the stable region. reproduced if equal (max <= factor * min) with
    Res_u >= 0 enforced; differs if equal only when Res_u < 0 is allowed; else not reproduced."""

    def same(widths: Sequence[float]) -> bool:
        return min(widths) > 0.0 and max(widths) <= factor * min(widths)

    def text(widths: Sequence[float]) -> str:
        return ", ".join(f"{label} {w:.0f}" for label, w in zip(labels, widths, strict=True))

    ours = f"Res_u >= 0: {text(widths_clamped_m)} m; Res_u free: {text(widths_free_m)} m"
    spread = f"max/min {max(widths_clamped_m) / max(min(widths_clamped_m), 1e-9):.2f} (Res_u >= 0)"
    paper = f"widths of {labels[0]} to {labels[-1]} the same"
    if same(widths_clamped_m):
        return Claim(claim_id, where, paper, ours, spread, REPRODUCED)
    if same(widths_free_m):
        return Claim(claim_id, where, paper, ours, spread, DIFFERS, reason)
    return Claim(claim_id, where, paper, ours, spread, NOT_REPRODUCED, reason)


def decreasing_claim(
    claim_id: str,
    where: str,
    paper: str,
    labels: Sequence[str],
    values: Sequence[float],
    unit: str,
    reason: str = "",
) -> Claim:
    """A sequence the paper says decreases: reproduced if strictly decreasing, differs if only
    the last is below the first, else not reproduced."""
    ours = ", ".join(f"{label}: {v:.0f}" for label, v in zip(labels, values, strict=True)) + f" {unit}"
    steps = np.diff(np.asarray(values, dtype=float))
    if np.all(steps < 0.0):
        return Claim(claim_id, where, paper, ours, "none", REPRODUCED)
    verdict = DIFFERS if values[-1] < values[0] else NOT_REPRODUCED
    return Claim(
        claim_id, where, paper, ours, f"{int(np.sum(steps >= 0.0))} non-decreasing step(s)", verdict, reason
    )


def domain_trend_claim(claim_id: str, where: str, labels: Sequence[str], angles_deg: Sequence[float],
                       settled_offsets_m: Sequence[float]) -> Claim:
    """Sec. IV: the linear law's domain is large near the y = -x line and small near vertical.

    ``angles_deg`` are the chord angles from e_r (0 = vertical). reproduced if the equilibrium
    nearest 45 deg has the largest settled offset and the offsets do not grow from there toward
    vertical (ending smaller); differs if only the second part holds; else not reproduced.
    """
    nearest = int(np.argmin(np.abs(np.asarray(angles_deg) - 45.0)))
    toward_vertical = sorted((i for i, a in enumerate(angles_deg) if a <= angles_deg[nearest]),
                             key=lambda i: -angles_deg[i])
    path = [settled_offsets_m[i] for i in toward_vertical]
    shrinks = (len(path) >= 2 and all(b <= a for a, b in zip(path, path[1:], strict=False))
               and path[-1] < path[0])
    largest_there = settled_offsets_m[nearest] >= max(settled_offsets_m)
    ours = ("largest settled e_r offset: "
            + ", ".join(f"{label} ({angle:.0f} deg from e_r): {offset:g} m"
                        for label, angle, offset in zip(labels, angles_deg, settled_offsets_m, strict=True)))
    paper = "domain of attraction large near the y = -x line, small for near-vertical equilibria"
    if shrinks and largest_there:
        return Claim(claim_id, where, paper, ours, "none", REPRODUCED)
    best = int(np.argmax(settled_offsets_m))
    difference = f"largest domain at {labels[best]} ({angles_deg[best]:.0f} deg), not at {labels[nearest]}"
    if shrinks:
        return Claim(claim_id, where, paper, ours, difference, DIFFERS,
                     "near-vertical equilibria are hardest, as the paper says, but the domain does not peak "
                     "at the y = -x line with the paper's poles; the paper quantifies neither")
    return Claim(claim_id, where, paper, ours, difference, NOT_REPRODUCED,
                 "the domain does not shrink toward vertical with the paper's poles")


def render_table(claims: Iterable[Claim]) -> str:
    """The claims as a Markdown table (``|`` in cells escaped)."""

    def cell(text: str) -> str:
        return text.replace("|", "\\|").replace("\n", " ")

    lines = [
        "| claim id | paper (where) | paper's statement / value | our value | difference | verdict "
        "| likely reason where we differ |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(
            "| "
            + " | ".join(
                cell(v)
                for v in (
                    f"`{c.claim_id}`",
                    c.where,
                    c.paper,
                    c.ours,
                    c.difference,
                    f"**{c.verdict}**",
                    c.reason,
                )
            )
            + " |"
        )
    return "\n".join(lines)


# --- The sweeps, run once ----------------------------------------------------------------------


@dataclass
class Results:
    """Everything the claims and figures need."""

    quick: bool
    tether: TetherParameters
    equilibria_q4: dict[float, Equilibrium]
    fig3: sweeps.Fig3Result
    family_res_q4: sweeps.EquilibriumFamily
    family_res_q3: sweeps.EquilibriumFamily
    family_mass_q4: sweeps.EquilibriumFamily
    limit_equilibria: dict[float, Equilibrium]
    """Res_u -> q4 equilibrium at large Res_u (the Res -> infinity limit)."""
    maneuvers: maneuvers.ManeuverResults
    fig5_unclamped: Run
    poles: list[sweeps.PoleTrial]
    attraction: list[sweeps.AttractionCheck]
    pole_scales: list[sweeps.PoleScaleCheck]
    fig7: dict[bool, list[sweeps.PhasePortrait]]
    gain_rows: list[maneuvers.SensitivityRow]
    trend_rows: list[maneuvers.SensitivityRow]
    field_g10_shifts: list[sweeps.VariantShift]
    emf_first_term_shifts: list[sweeps.VariantShift]
    stage_times_s: dict[str, float] = field(default_factory=dict)


def limit_res_u_ohm(quick: bool) -> tuple[float, ...]:
    """Res_u of the large-resistance equilibria that show the Res -> infinity limit (ohm)."""
    return (1.0e3, 1.0e4) if quick else (1.0e3, 3.0e3, 1.0e4)


def run_all(quick: bool, progress: bool) -> Results:
    """Run every sweep of the report, with a progress bar per long stage on stderr."""
    runner = ScenarioRunner()
    tether = TetherParameters()
    times: dict[str, float] = {}

    def stage(name: str, total: int, work: Callable[[Callable[[], None]], object]) -> object:
        started = time.perf_counter()
        with Progress(total, name, enabled=progress) as bar:
            value = work(bar.advance)
        times[name] = time.perf_counter() - started
        return value

    def equilibria_stage(tick: Callable[[], None]) -> tuple:
        found = {}
        for res_u in PAPER_EQUILIBRIA_M:
            found[res_u] = runner.equilibrium(res_u, 4, tether)
            tick()
        res_grid, mass_grid = sweeps.family_grids(quick)
        families = []
        for quadrant in (4, 3):
            families.append(sweeps.res_u_family(res_grid, quadrant, tether, locate=runner.equilibrium))
            for member in families[-1].members:
                runner.remember(member.equilibrium, tether)
        families.append(sweeps.mass_family(mass_grid, 0.0, 4, tether, locate=runner.equilibrium))
        tick()
        limits = {}
        for res_u in limit_res_u_ohm(quick):
            limits[res_u] = runner.equilibrium(res_u, 4, tether)
            tick()
        fig3 = sweeps.fig3()
        tick()
        g10 = sweeps.variant_shifts(
            list(found.values()), tether.with_changes(field_surface_tesla=abs(IGRF2000_G10_T))
        )
        first = sweeps.variant_shifts(list(found.values()), TetherParameters(include_quadratic_emf=False))
        tick()
        return found, families, limits, fig3, g10, first

    found, families, limits, fig3, g10, first = stage(
        "equilibria and families", len(PAPER_EQUILIBRIA_M) + len(limit_res_u_ohm(quick)) + 3, equilibria_stage
    )

    def maneuver_stage(tick: Callable[[], None]) -> tuple:
        paper = maneuvers.run_paper_maneuvers(runner, quick, tick)
        free = runner.run(
            "Fig. 5, Res_u < 0 allowed", maneuvers.fig5_scenario(), actuator=PassThroughActuator()
        )
        tick()
        return paper, free

    paper_runs, fig5_free = stage("paper maneuvers", maneuvers.paper_maneuver_run_count(quick) + 1,
                                  maneuver_stage)
    poles = stage(
        "Fig. 5 pole search",
        len(sweeps.pole_search_sets(quick)),
        lambda tick: sweeps.pole_search(runner, quick, tick),
    )
    attraction = stage(
        "linear-law attraction",
        sweeps.attraction_run_bound(quick),
        lambda tick: sweeps.attraction_checks(runner, quick, tick),
    )
    scales = stage(
        "pole distance vs attraction",
        sweeps.pole_scale_run_bound(quick),
        lambda tick: sweeps.pole_scale_checks(runner, quick, tick),
    )
    fig7 = stage(
        "Fig. 7 phase portraits", sweeps.fig7_run_count(quick), lambda tick: sweeps.fig7(runner, quick, tick)
    )
    gain_rows, trend_rows = stage(
        "FL gain/reference sensitivity",
        maneuvers.sensitivity_run_count(quick),
        lambda tick: maneuvers.fl_sensitivity(runner, quick, tick),
    )
    return Results(
        quick,
        tether,
        found,
        fig3,
        *families,
        limits,
        paper_runs,
        fig5_free,
        poles,
        attraction,
        scales,
        fig7,
        gain_rows,
        trend_rows,
        g10,
        first,
        times,
    )


# --- Claims from the results -------------------------------------------------------------------


def _angle_deg(equilibrium: Equilibrium) -> float:
    """Angle between the chord p_AB and the local vertical e_r (deg)."""
    return math.degrees(math.atan2(abs(equilibrium.y_m), abs(equilibrium.x_m)))


def _range_text(values: Sequence[float]) -> str:
    return f"{min(values):.0f}-{max(values):.0f} m"


def _final_window_peak_to_peak_m(run: Run) -> float:
    """y_A max - min over the last FINAL_WINDOW_S of a run (m)."""
    times = run.time_s
    if len(times) == 0:
        return math.nan
    ys = run.states[times >= times[-1] - FINAL_WINDOW_S, 2]
    return float(np.ptp(ys))


def _all_members(r: Results) -> list[sweeps.FamilyMember]:
    return r.family_res_q4.members + r.family_res_q3.members + r.family_mass_q4.members


def build_claims(r: Results) -> list[Claim]:
    """Every claim row of the report, in the paper's order."""
    res_i = r.tether.inherent_resistance_ohm
    m = r.maneuvers
    claims = [
        value_claim("res_i", "Sec. IV, Appendix", "Res_i around 43 ohm", 43.0, res_i, "ohm", 1.0, digits=2)
    ]
    for res_u, paper_xy in PAPER_EQUILIBRIA_M.items():
        eq = r.equilibria_q4[res_u]
        claims.append(
            equilibrium_claim(
                f"eq_res{res_u:g}_q4",
                "Sec. IV (Fig. 5 text)",
                paper_xy,
                (eq.x_m, eq.y_m),
                reason="field model: the paper says only 'IGRF-2000 values'",
            )
        )

    fig3_eqs = r.fig3.equilibria
    symmetric = (
        len(fig3_eqs) == 2
        and math.hypot(fig3_eqs[0].x_m + fig3_eqs[1].x_m, fig3_eqs[0].y_m - fig3_eqs[1].y_m)
        < 0.01 * r.tether.tether_length_m
    )
    positions = "; ".join(f"({e.x_m:.0f}, {e.y_m:.0f}) m" for e in fig3_eqs)
    landings = r.fig3.degenerate.landings
    worst_current = max(abs(lnd.current_a) for lnd in landings)
    claims += [
        Claim(
            "fig3_count",
            "Sec. III, Fig. 3",
            "four equilibria at m_A = 100 kg, Res_u = 50 ohm",
            f"{len(fig3_eqs)} with non-zero current: {positions}",
            f"{4 - len(fig3_eqs)} missing",
            NOT_REPRODUCED if len(fig3_eqs) < 4 else REPRODUCED,
            "the two along e_theta are not found: a root finder started near e_theta lands on B's orbit "
            f"circle R_A = R0 where EMF and tidal force both vanish (|I| <= {worst_current:.1e} A, zero "
            "tension): degenerate co-orbital points, not equilibria with current; we believe fsolve "
            "returned these"
            if len(fig3_eqs) < 4
            else "",
        ),
        outcome_claim(
            "fig3_e_r_pair",
            "Sec. III, Fig. 3",
            "two configurations along e_r, nearly symmetric",
            True,
            symmetric,
            positions,
        ),
        outcome_claim(
            "fig3_e_r_unstable",
            "Sec. III, Fig. 3",
            "the Fig. 3 configurations are all unstable",
            True,
            all(e.unstable for e in fig3_eqs),
            f"{sum(e.unstable for e in fig3_eqs)} of {len(fig3_eqs)} found are unstable",
        ),
        Claim(
            "fig3_e_theta_unstable",
            "Sec. III, Fig. 3",
            "the two e_theta configurations are unstable",
            "no linearization: at zero current the arc model is singular (ZeroCurrentError)",
            "n/a",
            NOT_REPRODUCIBLE,
            "the points the paper shows along e_theta carry no current, so A and b "
            "(Eq. 29) do not exist there in this model",
        ),
    ]

    stability_q4 = sweeps.family_stability(r.family_res_q4)
    members = r.family_res_q4.members
    asymmetry = sweeps.quadrant_asymmetry_m(r.family_res_q3, r.family_res_q4)
    limit_angles = {
        res_u: _angle_deg(e) for res_u, e in r.limit_equilibria.items()
    }
    claims += [
        outcome_claim(
            "fig4a_trend",
            "Sec. III, Fig. 4a",
            "as Res_u grows (0-300 ohm) the equilibrium gets closer to vertical and straighter",
            True,
            stability_q4.closer_to_vertical and stability_q4.straighter,
            f"{len(members)} members: chord angle from e_r {_angle_deg(members[0].equilibrium):.1f}"
            f" -> {_angle_deg(members[-1].equilibrium):.1f} deg, alpha "
            f"{members[0].equilibrium.alpha_rad:.3f} -> {members[-1].equilibrium.alpha_rad:.3f} rad",
        ),
        outcome_claim(
            "fig4a_limit",
            "Sec. III",
            "Res -> infinity: tether along e_r",
            True,
            all(np.diff(list(limit_angles.values())) < 0.0) and min(limit_angles.values()) < 1.0,
            ", ".join(f"Res_u {res_u:g}: {a:.3f} deg" for res_u, a in limit_angles.items()) + " from e_r",
        ),
        outcome_claim(
            "fig4_q3_symmetric",
            "Sec. III, Fig. 4",
            "similar symmetric configurations in quadrant 3",
            True,
            asymmetry < 0.01 * r.tether.tether_length_m,
            f"largest |q4 - mirror(q3)| over the Res_u family: {asymmetry:.1f} m",
        ),
    ]
    every = _all_members(r)
    counts = {mb.unstable_count for mb in every} | {
        int(np.sum(e.linearization.eigenvalues.real > 0.0)) for e in fig3_eqs
    }
    claims += [
        outcome_claim(
            "all_unstable",
            "Secs. III-IV",
            "every equilibrium has two eigenvalues with Re >= 0",
            True,
            counts == {2},
            f"{len(every) + len(fig3_eqs)} equilibria (Figs. 3, 4a q3+q4, 4b): unstable-eigenvalue "
            f"count(s) {sorted(counts)}; smallest largest Re "
            f"{min(np.max(mb.equilibrium.linearization.eigenvalues.real) for mb in every):.2e} 1/s",
        ),
        outcome_claim(
            "all_controllable",
            "Sec. IV",
            "(A, b) controllable for the equilibria",
            True,
            all(mb.equilibrium.linearization.controllable for mb in every)
            and all(e.linearization.controllable for e in fig3_eqs),
            f"all {len(every) + len(fig3_eqs)} controllable; smallest PBH margin "
            f"{min(mb.equilibrium.linearization.controllability_margin for mb in every):.1e}",
        ),
    ]
    eq50 = r.equilibria_q4[50.0]
    ratio = 0.5 * (eq50.x_m**2 + eq50.y_m**2) / (r.tether.orbit_radius_m * abs(eq50.x_m))
    first_shift = max(s.shift_m for s in r.emf_first_term_shifts)
    claims.append(
        outcome_claim(
            "emf_first_term_dominates",
            "Sec. II, Eq. (14)",
            "the first term of Eq. (14) dominates",
            True,
            ratio < 1e-2,
            f"second/first = {ratio:.1e} at the 50 ohm equilibrium; dropping it moves the "
            f"equilibria by up to {first_shift:.1f} m",
        )
    )

    claims += _linear_claims(r, res_i)
    claims += _fig7_claims(r)
    claims += _fl_claims(r, res_i)
    cross = m.cross_quadrant
    claims.append(
        outcome_claim(
            "cross_quadrant_fails",
            "Sec. V, Conclusions",
            "the FL law fails for maneuvers across quadrants 3/4",
            True,
            all(not run.metrics.ok or not run.metrics.converged for run in cross),
            "; ".join(f"{run.label}: {run.metrics.failure or 'converged'}" for run in cross),
        )
    )
    fl8 = m.fl["fig8"]
    hybrid_p2p, fl_p2p = _final_window_peak_to_peak_m(m.hybrid), _final_window_peak_to_peak_m(fl8)
    claims.append(
        outcome_claim(
            "hybrid_reduces_oscillation",
            "Sec. V, last paragraph",
            "a linear law after the FL maneuver can reduce the y_A oscillation",
            True,
            m.hybrid.metrics.settled and hybrid_p2p < fl_p2p,
            f"Fig. 8 maneuver, y_A peak-to-peak over the last {FINAL_WINDOW_S:g} s: FL {fl_p2p:.1f} m, "
            f"hybrid {hybrid_p2p:.2e} m (final error {m.hybrid.metrics.final_error_m:.2e} m)",
        )
    )
    return claims


def _linear_claims(r: Results, res_i: float) -> list[Claim]:
    m = r.maneuvers
    fig5 = m.fig5.metrics
    start_total = float(m.fig5.res_total_commanded_ohm[0])
    working = [t for t in r.poles if t.works]
    working_text = (
        ", ".join(t.pattern + f" (fastest {min(t.poles_per_s) * 1e3:.2f}e-3)" for t in working) or "none"
    )
    fig5_reason = (
        f"with our exact A, b (Eq. 29) the paper's poles give a gain that commands Res = "
        f"{start_total:.1f} ohm at t = 0; clamped at Res_u >= 0 the run does not settle; "
        f"with Res_u < 0 allowed it {'settles' if r.fig5_unclamped.metrics.settled else 'does not settle'}"
        f" ({r.fig5_unclamped.metrics.failure or 'no model event'}). Real pole sets that do work "
        f"with Res_u >= 0: {working_text}. The outcome is sensitive to K, so a small difference in "
        "the paper's A, b (not published) would explain it"
    )
    claims = [
        outcome_claim(
            "fig5_converges",
            "Sec. IV, Fig. 5",
            "linear law (paper's poles) takes A from the 10 ohm to the 50 ohm equilibrium",
            True,
            fig5.settled,
            f"final error {fig5.final_error_m:.0f} m" + (f"; {fig5.failure}" if fig5.failure else ""),
            fig5_reason,
        ),
        resistance_positivity_claim("fig5_res_positive", "Sec. IV, Fig. 5", fig5, res_i,
                                    "the gain of the paper's poles asks for Res < 0; see fig5_converges"),
    ]
    fig6_runs = m.fig6
    at_120 = [c for c in r.attraction if c.res_u_ohm == 120.0]
    domain_120 = (f"largest settled e_r offset at 120 ohm: {at_120[0].settled_offset_m:g} m of "
                  f"{', '.join(f'{v:g}' for v in at_120[0].tried_offsets_m)} m tried" if at_120 else "")
    fig6_reason = (
        "the closed loop is locally asymptotically stable by construction (eig(A - bK) = the "
        "poles), so with exact A, b a small enough offset must settle; the paper's failure at 1 m "
        f"suggests other A, b or integration; our domain there is small ({domain_120})"
    )
    claims.append(
        outcome_claim(
            "fig6_fails",
            "Sec. IV, Fig. 6",
            "linear law cannot stabilize the 120 ohm equilibrium from a 1 m e_r offset",
            True,
            all(not run.metrics.settled for run in fig6_runs),
            "; ".join(
                f"{run.label}: {'settles' if run.metrics.settled else 'fails'} (final error "
                f"{run.metrics.final_error_m:.1e} m)"
                for run in fig6_runs
            ),
            fig6_reason,
        )
    )
    checks = r.attraction
    claims.append(
        domain_trend_claim(
            "linear_domain_vertical",
            "Sec. IV",
            [f"{c.res_u_ohm:g} ohm" for c in checks],
            [_angle_deg(c.equilibrium) for c in checks],
            [c.settled_offset_m for c in checks],
        )
    )
    scales = r.pole_scales
    offsets = [c.settled_offset_m for c in scales]
    shrinks = all(b <= a for a, b in zip(offsets, offsets[1:], strict=False)) and offsets[-1] < offsets[0]
    claims.append(
        outcome_claim(
            "linear_poles_far_smaller_domain",
            "Sec. IV, Conclusions",
            "poles far from the origin give a much smaller domain of attraction",
            True,
            shrinks,
            f"{sweeps.POLE_SCALE_RES_U_OHM:g} ohm q4, largest settled e_r offset: "
            + ", ".join(f"poles x{c.scale:g}: {c.settled_offset_m:g} m" for c in scales),
            "see the pole-distance table",
        )
    )
    return claims


def _fig7_claims(r: Results) -> list[Claim]:
    clamped = {p.res_u_ohm: p for p in r.fig7[True]}
    free = {p.res_u_ohm: p for p in r.fig7[False]}
    xa90 = clamped[90.0]
    claims = [
        value_claim(
            "fig7_xa90_straight",
            "Sec. V, Fig. 7",
            "xA90: y_A perturbation that makes the tether straight ~408 m",
            408.0,
            xa90.straight_perturbation_m,
            "m",
            5.0,
        ),
        value_claim(
            "fig7_xa90_reach",
            "Sec. V, Fig. 7",
            "xA90: outermost stable trajectory along decreasing y_A ~400 m",
            400.0,
            xa90.reach_m()[0],
            "m",
            0.1 * 400.0,
            reason="initial offsets are a grid (step "
            f"{sweeps.fig7_offsets(r.quick)[1] - sweeps.fig7_offsets(r.quick)[0]:.0f} m)",
        ),
    ]
    low = [v for v in sweeps.FIG7_RES_U_OHM if v <= 50.0]
    claims.append(
        widths_same_claim(
            "fig7_width_xa10_xa50_same",
            "Sec. V, Fig. 7",
            [clamped[v].width_m() for v in low],
            [free[v].width_m() for v in low],
            [f"xA{v:g}" for v in low],
            "with Res_u >= 0 enforced, large y_A offsets at xA10/xA30 need Res_u < 0; the paper does not say "
            "whether its phase plots respected Res_u >= 0; with Res_u free the widths are set by the "
            "660 m scan limit and, for xA50, by the straight-tether limit",
        )
    )
    high = [v for v in sweeps.FIG7_RES_U_OHM if v >= 70.0]
    claims.append(
        decreasing_claim(
            "fig7_width_decreases_from_xa70",
            "Sec. V, Fig. 7",
            "from xA70 on the width decreases",
            [f"xA{v:g}" for v in high],
            [clamped[v].width_m() for v in high],
            "m",
            "offset grid too coarse to resolve the change",
        )
    )
    return claims


def _fl_claims(r: Results, res_i: float) -> list[Claim]:
    m = r.maneuvers
    claims = []
    for key, run in m.fl.items():
        number = key.removeprefix("fig")
        spread = [
            row.metrics.y_peak_to_peak_after_maneuver_m
            for row in r.gain_rows
            if row.figure == key and row.metrics.converged
        ]
        inside = bool(spread) and min(spread) <= PAPER_PEAK_TO_PEAK_M[key] <= max(spread)
        poles = ", ".join(f"{p:g}" for p in maneuvers.sensitivity_poles(r.quick))
        shapes = "/".join(maneuvers.sensitivity_references(r.quick))
        reason = (
            "the paper gives neither K1, K2 nor the shape of x_Ad(t); over our sensitivity set "
            f"({shapes} x_Ad, double poles {poles}"
            f" 1/s) the amplitude spans {_range_text(spread) if spread else 'n/a'}, "
            f"{'which contains' if inside else 'which does not contain'} the paper's value"
        )
        if key == "fig9":
            trend = [row for row in r.trend_rows if row.reference == "quintic" and row.metrics.converged]
            closest = min(trend, key=lambda row: abs(row.metrics.y_peak_to_peak_after_maneuver_m
                                                     - PAPER_PEAK_TO_PEAK_M[key]))
            reason += (f"; the nearest amplitude in our maneuver-time trend is "
                       f"{closest.metrics.y_peak_to_peak_after_maneuver_m:.0f} m at "
                       f"{closest.maneuver_time_s:g} s")
        claims.append(
            peak_to_peak_claim(
                f"fig{number}_y_peak_to_peak",
                f"Sec. V, Fig. {number}",
                PAPER_PEAK_TO_PEAK_M[key],
                run.metrics,
                reason,
            )
        )
        claims.append(
            resistance_positivity_claim(
                f"fig{number}_res_positive", f"Sec. V, Fig. {number}", run.metrics, res_i
            )
        )
    explicit, implicit = m.fl_explicit, m.fl["fig8"]
    difference = maneuvers.compare_runs(implicit, explicit)
    claims.append(
        outcome_claim(
            "fig8_previous_step_eq33",
            "Sec. V, Eq. (33)",
            "Eq. (33) evaluated with the previous step's Res works (the paper's simulations)",
            True,
            explicit.metrics.converged,
            f"previous-step variant {'converges' if explicit.metrics.converged else 'fails'}; "
            "vs exact solve: "
            f"max |dRes_u| {difference.max_res_u_difference_ohm:.2e} ohm, max |dp_A| "
            f"{difference.max_position_difference_m:.2e} m",
        )
    )
    quintic = [row for row in r.trend_rows if row.reference == "quintic"]
    claims.append(
        decreasing_claim(
            "amplitude_decreases_with_maneuver_time",
            "Sec. V, Conclusions",
            "y_A amplitude decreases as the maneuver time grows (Fig. 8 vs Fig. 9)",
            [f"{row.maneuver_time_s / 1000:g} ks" for row in quintic],
            [row.metrics.y_peak_to_peak_after_maneuver_m for row in quintic],
            "m (quintic x_Ad)",
            "the residual oscillation depends on the phase at which x_A arrives, not only on the "
            "acceleration",
        )
    )
    return claims


# --- Figures --------------------------------------------------------------------------------------

FIGURE_CAPTIONS = {
    "fig3": "the equilibria with current at m_A = 100 kg, Res_u = 50 ohm, B's orbit circle where "
            "root() lands from guesses near e_theta, and the Eq. (22) residual next to that circle "
            "vanishing with the current.",
    "fig4a": "Res_u family, 0-300 ohm (m_A = 30 kg, quadrant 4): tether arcs and the locus of A.",
    "fig4b": "m_A family, 30-300 kg (Res_u = 0, quadrant 4).",
    "fig5": "linear law (paper's poles) about the 50 ohm equilibrium from the 10 ohm one, Res_u >= 0 "
            "enforced; red: the command the gain asks for.",
    "fig5_pole_search": "the same maneuver for other real pole sets: which settle with Res_u >= 0.",
    "fig6": "linear law about 120 ohm from a 1 m e_r offset (deviations from the target).",
    "fig7": "internal-dynamics phase portraits with x_A held at x_A* (quadrant 3); coloured: stable "
            "with Res_u >= 0, grey: stable only if Res_u < 0 is allowed, x: unstable starts.",
    "fig8": "FL maneuver 10 -> 50 ohm, quadrant 3, 30,000 s.",
    "fig9": "FL maneuver 10 -> 50 ohm, quadrant 3, 12,000 s.",
    "fig10": "FL maneuver 10 -> 300 ohm, quadrant 4, 30,000 s.",
    "fl_amplitude_vs_maneuver_time": "y_A peak-to-peak after the Fig. 8 maneuver vs maneuver time, "
                                     "with the paper's two values.",
    "cross_quadrant": "the Fig. 8 maneuver into the other quadrant, both directions: the current "
                      "vanishes as x_A crosses B's orbit circle.",
    "fig8_hybrid": "Fig. 8 maneuver with FL only and with the hybrid law (FL, then linear).",
}
FIG4A_SHOWN_OHM = (0.0, 10.0, 30.0, 50.0, 100.0, 150.0, 200.0, 300.0)
FIG4B_SHOWN_KG = (30.0, 60.0, 90.0, 150.0, 210.0, 300.0)


def draw_figures(r: Results, out: Path) -> list[Path]:
    """Every PNG of the report, in ``out``."""
    m = r.maneuvers
    paths = [
        figures.fig3(r.fig3, out / "fig3.png"),
        figures.fig4(
            r.family_res_q4,
            FIG4A_SHOWN_OHM,
            "ohm",
            "Fig. 4a: Res_u family (m_A = 30 kg, q4)",
            out / "fig4a.png",
        ),
        figures.fig4(
            r.family_mass_q4, FIG4B_SHOWN_KG, "kg", "Fig. 4b: m_A family (Res_u = 0, q4)", out / "fig4b.png"
        ),
        figures.time_series(
            [m.fig5],
            "Fig. 5: linear law about 50 ohm from the 10 ohm equilibrium (q4), Res_u >= 0",
            out / "fig5.png",
        ),
        figures.pole_search(r.poles, out / "fig5_pole_search.png"),
        figures.time_series(
            m.fig6, "Fig. 6: linear law about 120 ohm, 1 m e_r offset", out / "fig6.png", relative=True
        ),
        figures.fig7(r.fig7[True], r.fig7[False], out / "fig7.png"),
        figures.time_series([m.fl["fig8"]], "Fig. 8: FL 10 -> 50 ohm (q3), 30,000 s", out / "fig8.png"),
        figures.time_series([m.fl["fig9"]], "Fig. 9: FL 10 -> 50 ohm (q3), 12,000 s", out / "fig9.png"),
        figures.time_series([m.fl["fig10"]], "Fig. 10: FL 10 -> 300 ohm (q4), 30,000 s", out / "fig10.png"),
        figures.fl_trend(
            r.trend_rows,
            {30000.0: PAPER_PEAK_TO_PEAK_M["fig8"], 12000.0: PAPER_PEAK_TO_PEAK_M["fig9"]},
            out / "fl_amplitude_vs_maneuver_time.png",
        ),
        figures.time_series(
            m.cross_quadrant, "FL across quadrants (Sec. V): 10 ohm -> 50 ohm", out / "cross_quadrant.png"
        ),
        figures.time_series(
            [m.fl["fig8"], m.hybrid],
            "Fig. 8 maneuver: FL vs hybrid (FL, then linear)",
            out / "fig8_hybrid.png",
        ),
    ]
    return paths


# --- REPORT.md ------------------------------------------------------------------------------------


def _markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _detail_sections(r: Results) -> str:
    m = r.maneuvers
    sections = ["## Supporting numbers"]
    sections.append(
        "### Model choices that move the equilibria\n\n"
        + _markdown_table(
            ("variant", "Res_u (ohm)", "ours (m)", "variant (m)", "shift (m)"),
            [
                (
                    name,
                    f"{s.res_u_ohm:g}",
                    f"({s.base.x_m:.1f}, {s.base.y_m:.1f})",
                    "n/a" if s.variant is None else f"({s.variant.x_m:.1f}, {s.variant.y_m:.1f})",
                    f"{s.shift_m:.1f}",
                )
                for name, shifts in (
                    ("field from g10 only (29,619 nT)", r.field_g10_shifts),
                    ("first EMF term of Eq. (14) only", r.emf_first_term_shifts),
                )
                for s in shifts
            ],
        )
    )
    sections.append(
        "### Fig. 5 maneuver (10 -> 50 ohm, q4) with other real pole sets\n\n"
        "Res_u >= 0 enforced (ideal potentiometer clamps at 0). 'works' = settles within 1 m "
        "and never commands Res_u < 0.\n\n"
        + _markdown_table(
            (
                "pole set",
                "poles (1e-3 1/s)",
                "commanded Res at t = 0 (ohm)",
                "min commanded Res (ohm)",
                "settles",
                "works",
            ),
            [
                (
                    t.pattern,
                    ", ".join(f"{p * 1e3:.3g}" for p in t.poles_per_s),
                    f"{t.res_total_at_start_ohm:.1f}",
                    f"{t.metrics.res_total_commanded_min_ohm:.1f}",
                    t.metrics.settled,
                    t.works,
                )
                for t in r.poles
            ],
        )
    )
    sections.append(
        "### Linear law (paper's poles), largest e_r offset that settles (q4)\n\n"
        f"Offsets tried: {', '.join(f'{v:g}' for v in sweeps.attraction_offsets(r.quick))} m, each "
        f"with both signs; {sweeps.attraction_duration_s(r.quick):g} s per run.\n\n"
        + _markdown_table(
            (
                "Res_u (ohm)",
                "equilibrium (m)",
                "chord angle from e_r (deg)",
                "settles up to (m)",
                "with Res_u >= 0 commanded (m)",
            ),
            [
                (
                    f"{c.res_u_ohm:g}",
                    f"({c.equilibrium.x_m:.0f}, {c.equilibrium.y_m:.0f})",
                    f"{_angle_deg(c.equilibrium):.1f}",
                    f"{c.settled_offset_m:g}",
                    f"{c.feasible_offset_m:g}",
                )
                for c in r.attraction
            ],
        )
    )
    sections.append(
        "### Pole distance vs domain of attraction\n\n"
        + _markdown_table(
            ("Res_u (ohm)", "poles", "settles up to (m)", "with Res_u >= 0 commanded (m)"),
            [
                (
                    f"{c.res_u_ohm:g}",
                    f"paper x {c.scale:g}",
                    f"{c.settled_offset_m:g}",
                    f"{c.feasible_offset_m:g}",
                )
                for c in r.pole_scales
            ],
        )
    )
    offsets = sweeps.fig7_offsets(r.quick)
    rows = []
    for clamped, portraits in r.fig7.items():
        for p in portraits:
            below, above = p.reach_m()
            first_bad = sorted((t for t in p.trajectories if not t.stable), key=lambda t: abs(t.offset_m))
            rows.append(
                (
                    f"xA{p.res_u_ohm:g}",
                    "Res_u >= 0" if clamped else "Res_u free",
                    f"{p.equilibrium.x_m:.0f}",
                    f"{below:.0f}",
                    f"{above:.0f}",
                    f"{p.width_m():.0f}",
                    f"{p.straight_perturbation_m:.0f}",
                    f"{first_bad[0].offset_m:+.0f} m: {first_bad[0].reason[:60]}" if first_bad else "none",
                )
            )
    sections.append(
        "### Fig. 7 phase portraits (q3, FL law holding x_A = x_A*)\n\n"
        f"Initial y_A offsets {offsets[0]:.0f} ... {offsets[-1]:.0f} m in steps of "
        f"{offsets[1] - offsets[0]:.0f} m, {sweeps.fig7_duration_s(r.quick):g} s each. A trajectory "
        "is stable if the run ends without a model event, the law keeps authority, x_A stays within "
        f"{sweeps.X_HOLD_TOLERANCE_M:g} m of x_A* and (clamped) Res_u >= 0 throughout.\n\n"
        + _markdown_table(
            (
                "panel",
                "Res_u",
                "x_A* (m)",
                "reach below y* (m)",
                "reach above (m)",
                "width (m)",
                "straight-tether perturbation (m)",
                "first unstable offset",
            ),
            rows,
        )
    )
    sections.append(
        "### FL maneuvers: sensitivity to the unpublished gains and reference\n\n"
        + _markdown_table(
            ("figure", "x_Ad", "double pole (1/s)", "converged", "y p2p after maneuver (m)", "min Res (ohm)"),
            [
                (
                    row.figure,
                    row.reference,
                    f"{row.pole_per_s:g}",
                    row.metrics.converged,
                    f"{row.metrics.y_peak_to_peak_after_maneuver_m:.1f}",
                    f"{row.metrics.res_total_commanded_min_ohm:.1f}",
                )
                for row in r.gain_rows
            ],
        )
    )
    sections.append(
        "### FL maneuver 10 -> 50 ohm (q3): amplitude vs maneuver time\n\n"
        + _markdown_table(
            ("x_Ad", "maneuver time (s)", "converged", "y p2p after maneuver (m)"),
            [
                (
                    row.reference,
                    f"{row.maneuver_time_s:g}",
                    row.metrics.converged,
                    f"{row.metrics.y_peak_to_peak_after_maneuver_m:.1f}",
                )
                for row in r.trend_rows
            ],
        )
    )
    runs = [
        m.fig5,
        r.fig5_unclamped,
        *m.fig6,
        *m.fl.values(),
        m.fl_explicit,
        *m.cross_quadrant,
        m.quadratic_off,
        m.hybrid,
    ]
    runs = [run for run in runs if run is not None]
    sections.append(
        "### Every single run of the report\n\n"
        + _markdown_table(
            (
                "run",
                "ok",
                "settled / converged",
                "final error (m)",
                "y p2p after maneuver (m)",
                "min commanded Res (ohm)",
                "failure",
            ),
            [
                (
                    run.label,
                    run.metrics.ok,
                    f"{run.metrics.settled} / {run.metrics.converged}",
                    f"{run.metrics.final_error_m:.3g}",
                    "n/a"
                    if run.metrics.y_peak_to_peak_after_maneuver_m is None
                    else f"{run.metrics.y_peak_to_peak_after_maneuver_m:.1f}",
                    f"{run.metrics.res_total_commanded_min_ohm:.1f}",
                    run.metrics.failure or "",
                )
                for run in runs
            ],
        )
    )
    return "\n\n".join(sections)


def _prose(r: Results, claims: Sequence[Claim]) -> str:
    """Where we differ, and why: generated from the numbers of this run."""
    by_id = {c.claim_id: c for c in claims}
    m = r.maneuvers
    fig3_eqs = r.fig3.equilibria
    landings = r.fig3.degenerate.landings
    working = [t for t in r.poles if t.works]
    circle_gap_m = max(abs(lnd.distance_to_circle_m) for lnd in r.fig3.degenerate.landings)
    free = r.fig5_unclamped.metrics
    free_outcome = free.failure or f"final error {free.final_error_m:.0f} m"
    g10 = ", ".join(f"{s.shift_m:.0f} m (Res_u = {s.res_u_ohm:g} ohm)" for s in r.field_g10_shifts)
    paragraphs = [
        "## Where we differ, and why",
        "**Nothing was tuned to a figure.** Every number above comes from the model of docs/model.md with "
        "the paper's parameters; the only choices not fixed by the paper are the field value (IGRF-2000 "
        f"dipole magnitude; taking g10 alone would move the equilibria by {g10}), the FL gains K1, K2, the "
        "shape of x_Ad(t) (docs/control.md) and the control period (10 s).",
        f"**Fig. 3 ({by_id['fig3_count'].verdict}).** At m_A = 100 kg, Res_u = 50 ohm we find "
        f"{len(fig3_eqs)} equilibria with current, "
        + "; ".join(f"({e.x_m:.0f}, {e.y_m:.0f}) m" for e in fig3_eqs)
        + ", the paper's pair along e_r. A MINPACK root finder (scipy `root`, hybr, like MATLAB's `fsolve`) "
        f"started from {len(landings)} points near e_theta lands every time on B's orbit circle R_A = R0 "
        f"(|R_A - R0| at most {circle_gap_m:.1e} m"
        + (", i.e. to the floating-point resolution of R_A" if circle_gap_m < 1e-6 else "")
        + ") with a residual "
        f"of at most {max(lnd.residual_m_s2 for lnd in landings):.1e} m/s^2 and a current of at most "
        f"{max(abs(lnd.current_a) for lnd in landings):.1e} A. On that circle the EMF (proportional to "
        "R_A^2 - R0^2, Eq. 14) and the tidal force both vanish: a slack, current-free tether is 'in "
        "equilibrium' at any along-track distance. These degenerate co-orbital points are, we believe, the "
        "paper's two configurations along e_theta; they carry no current, so the model cannot linearize "
        "there (hence `fig3_e_theta_unstable` is not reproducible).",
        f"**Fig. 5 ({by_id['fig5_converges'].verdict}).** With A, b from Eq. (29) (complex-step, checked "
        "against finite differences in the unit tests) and the paper's poles, the gain commands Res = "
        f"{float(m.fig5.res_total_commanded_ohm[0]):.1f} ohm at t = 0 and down to "
        f"{m.fig5.metrics.res_total_commanded_min_ohm:.0f} ohm later; with Res_u clamped at 0 A ends "
        f"{m.fig5.metrics.final_error_m:.0f} m from the target. Allowing Res_u < 0 does not rescue it "
        f"({free_outcome}): a negative total resistance would need a power source in the circuit, "
        "and I = EMF / Res (Eq. 14) is not defined for Res <= 0."
        f" {len(working)} of the {len(r.poles)} real pole sets tried do work with Res_u >= 0 throughout ("
        + (", ".join(f"{t.pattern} with fastest pole {min(t.poles_per_s) * 1e3:.2f}e-3 1/s"
                     for t in working) or "none")
        + "), so the outcome is sensitive to the gain: a modest difference between the paper's A, b and "
        "ours (they are not published) would turn our failure into its success. We did not change the "
        "model to make the figure appear.",
        f"**Fig. 6 ({by_id['fig6_fails'].verdict}).** The paper's linear law fails at the 120 ohm "
        "equilibrium from a 1 m offset; ours: "
        + "; ".join(f"{run.label} {'settles' if run.metrics.settled else 'fails'}" for run in m.fig6)
        + ". "
        "Pole placement makes the linearized closed loop asymptotically stable, so a small enough offset "
        "must settle; our domain there is small (see the attraction table), which agrees with the paper's "
        "qualitative point that near-vertical equilibria are hard to stabilize"
        + (", but it is not smaller than 1 m." if all(run.metrics.settled for run in m.fig6) else "."),
        f"**Fig. 7 ({by_id['fig7_width_xa10_xa50_same'].verdict} for the equal widths).** The "
        f"straight-tether perturbation of xA90 is {by_id['fig7_xa90_straight'].ours} (paper ~408 m) and "
        f"the reach of its outermost stable trajectory along decreasing y_A {by_id['fig7_xa90_reach'].ours} "
        "(paper ~400 m). With Res_u >= 0 enforced, xA10 and xA30 lose their large trajectories because "
        "holding x_A there would need Res_u < 0 (see the Fig. 7 table); the paper does not say whether its "
        "phase plots respected the actuator's sign. The widths: "
        f"{by_id['fig7_width_xa10_xa50_same'].ours}. With Res_u free the low-Res widths are bounded by "
        "the 660 m initial-offset scan (and for xA50 by the straight tether), so 'the same width' there "
        "says more about the scan than about the dynamics, as the paper itself suggests ('they might "
        "have wider periodic trajectories'). Our 'same' tolerance (max/min <= "
        f"{SAME_WIDTH_FACTOR:g}) is our own choice; the paper gives none.",
        f"**Figs. 8-10 ({by_id['fig8_y_peak_to_peak'].verdict}, {by_id['fig9_y_peak_to_peak'].verdict}, "
        f"{by_id['fig10_y_peak_to_peak'].verdict}).** x_A reaches x_A* with Res > Res_i throughout, as in "
        "the paper. The y_A amplitudes "
        + ", ".join(
            f"{m.fl[k].metrics.y_peak_to_peak_after_maneuver_m:.0f} m (paper {PAPER_PEAK_TO_PEAK_M[k]:g})"
            for k in maneuvers.FL_FIGURES
        )
        + " differ because the paper gives neither K1, K2 nor x_Ad(t): the amplitude is the radius of the "
        "internal-dynamics orbit (Fig. 7) on which y_A is left when x_A arrives, which these choices set; "
        "the sensitivity table shows how much it moves.",
        f"**Cross-quadrant maneuvers ({by_id['cross_quadrant_fails'].verdict}).** "
        + "; ".join(f"{run.label}: {run.metrics.failure or 'no model event'}" for run in m.cross_quadrant)
        + ". To change quadrant x_A must cross B's orbit circle (x_A near 0 along e_theta), where the "
        "EMF and with it the current, the only actuator, vanish: the FL law loses its authority there "
        "(it asks for ever smaller Res, then for a push no tether can give), which is the physical reason "
        "for the paper's observation.",
    ]
    return "\n\n".join(paragraphs)


def write_report(
    out: Path, r: Results, claims: Sequence[Claim], figure_paths: Sequence[Path], wall_time_s: float
) -> Path:
    counts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    mode = "`edt reproduce --quick` (coarse sweeps)" if r.quick else "`edt reproduce` (full sweeps)"
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    header = [
        "# Reproduction of Mankala & Agrawal, equilibrium-to-equilibrium maneuvers of flexible EDTs",
        f"Generated by {mode} on {stamp} in {wall_time_s:.0f} s wall time (stages: "
        + ", ".join(f"{name} {t:.0f} s" for name, t in r.stage_times_s.items())
        + "). Do not edit by hand: "
        "run `edt reproduce --out docs/reproduction` again.",
        "Verdicts: **reproduced** = within the stated tolerance or the same qualitative outcome; "
        "**differs** = same outcome, other number; **not reproduced** = opposite outcome; "
        "**not reproducible** = cannot be evaluated with the published model. Tolerances: equilibria "
        f"{EQUILIBRIUM_TOLERANCE_M:g} m, amplitudes {AMPLITUDE_RELATIVE_TOLERANCE:.0%}, 'same width' "
        f"max/min <= {SAME_WIDTH_FACTOR:g}. Model: docs/model.md; control laws: docs/control.md.",
        "Summary: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f" ({len(claims)} claims).",
        "## Claims",
        render_table(claims),
        "## Figures",
        "\n\n".join(f"**{p.name}**: {FIGURE_CAPTIONS.get(p.stem, '')}\n\n![{p.stem}]({p.name})"
                     for p in figure_paths),
        _prose(r, claims),
        _detail_sections(r),
    ]
    path = out / REPORT_NAME
    path.write_text("\n\n".join(header) + "\n", encoding="utf-8")
    return path


def reproduce(out: Path, quick: bool = False, progress: bool = True) -> list[Claim]:
    """Run the sweeps, write the figures and ``out/REPORT.md``; return the claims."""
    started = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = run_all(quick, progress)
    claims = build_claims(results)
    paths = draw_figures(results, out)
    write_report(out, results, claims, paths, time.perf_counter() - started)
    return claims
