"""The paper's claims, each a :class:`~edt_tether.analysis.claims.Claim` computed from the
reproduction's :class:`~edt_tether.analysis.stages.Results`, in the paper's order."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from edt_tether.analysis import maneuvers, sweeps
from edt_tether.analysis.claims import (
    FINAL_WINDOW_S,
    NOT_REPRODUCED,
    NOT_REPRODUCIBLE,
    REPRODUCED,
    Claim,
    decreasing_claim,
    domain_trend_claim,
    equilibrium_claim,
    outcome_claim,
    peak_to_peak_claim,
    resistance_positivity_claim,
    value_claim,
    widths_same_claim,
)
from edt_tether.analysis.maneuvers import Run
from edt_tether.model.equilibria import Equilibrium

if TYPE_CHECKING:
    from edt_tether.analysis.stages import Results

PAPER_EQUILIBRIA_M = {10.0: (1153.0, -3597.0), 50.0: (3434.0, -3026.0)}
"""Sec. IV: the equilibria of Res_u = 10 and 50 ohm at m_A = 30 kg (quadrant 4)."""
PAPER_PEAK_TO_PEAK_M = {"fig8": 35.0, "fig9": 1000.0, "fig10": 90.0}
"""Sec. V: y_A peak-to-peak amplitudes after the maneuvers of Figs. 8-10."""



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
