"""REPORT.md: the claims table, the figures, the prose on where we differ, the supporting tables.

Everything here formats numbers computed elsewhere (:mod:`~edt_tether.analysis.stages`,
:mod:`~edt_tether.analysis.paper_claims`); it runs no simulation.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from datetime import UTC, datetime
from pathlib import Path

from edt_tether.analysis import maneuvers, sweeps
from edt_tether.analysis.claims import (
    AMPLITUDE_RELATIVE_TOLERANCE,
    EQUILIBRIUM_TOLERANCE_M,
    SAME_WIDTH_FACTOR,
    VERDICTS,
    Claim,
    render_table,
)
from edt_tether.analysis.design_report import design_section
from edt_tether.analysis.paper_claims import PAPER_PEAK_TO_PEAK_M, _angle_deg
from edt_tether.analysis.report_figures import FIGURE_CAPTIONS
from edt_tether.analysis.stages import Results

REPORT_NAME = "REPORT.md"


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
        *([design_section(r.design, r.tether.inherent_resistance_ohm)] if r.design is not None else []),
        "## Figures",
        "\n\n".join(f"**{p.name}**: {FIGURE_CAPTIONS.get(p.stem, '')}\n\n![{p.stem}]({p.name})"
                     for p in figure_paths),
        _prose(r, claims),
        _detail_sections(r),
    ]
    path = out / REPORT_NAME
    path.write_text("\n\n".join(header) + "\n", encoding="utf-8")
    return path
