"""REPORT.md's "Beyond the paper" section: the design rows with their commands and the tables
behind them (designed-gain search, domains along the family, scheduled vs FL, current needs)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from edt_tether.analysis.design_study import (
    CURRENT_LIMITS_A,
    DesignResults,
    design_claims,
    maneuver_figures,
)
from edt_tether.control import design
from edt_tether.control.design import closed_loop_poles
from edt_tether.control.scheduled import PROBE_DIRECTIONS, PROBE_RADII_M


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A Markdown table (``|`` in the header and cells escaped)."""
    def cell(value: object) -> str:
        return str(value).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _number(value: float, digits: str = ".1f") -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:{digits}}"


def design_section(results: DesignResults, res_i_ohm: float) -> str:
    """The whole section, from the design study's results."""
    rows = design_claims(results, res_i_ohm)
    sections = [
        "## Beyond the paper: controller design",
        "Rows for what the paper suggests but does not do (docs/control.md describes the laws). "
        "Each gives the command that reproduces it.",
        markdown_table(("id", "paper (where)", "paper's suggestion", "our result", "difference", "verdict",
                        "command"),
                       [(f"`{c.claim_id}`", c.where, c.paper, c.ours, c.difference, f"**{c.verdict}**",
                         f"`{command}`") for c, command in rows]),
        _gain_tables(results),
        _family_table(results),
        _comparison_table(results),
        _current_table(results),
    ]
    return "\n\n".join(sections)


def _gain_tables(results: DesignResults) -> str:
    probes = (f"centre and {PROBE_DIRECTIONS} points on rings of "
              f"{', '.join(f'{r:g}' for r in PROBE_RADII_M)} m, each settled with Res_u >= 0 throughout")
    keys = sorted(results.search[0].radii_m) if results.search else []
    best = max(results.search, key=lambda row: row.score) if results.search else None
    chosen = [row for row in results.search if row.chosen]
    verdict = ("the code's constants score best" if chosen and best is chosen[0]
               else f"the best candidate is a = {best.degree_of_stability:g}, rho = {best.control_weight:g}"
                    " (score " + f"{best.score:.2f}); the code's constants score "
                    + (f"{chosen[0].score:.2f}" if chosen else "n/a (not in this run's candidates)")
               if best is not None else "no candidates")
    table = markdown_table(
        ("a (x w)", "rho", *(f"{r:g} ohm q{q} (m)" for r, q in keys), "score", "in the code"),
        [(f"{row.degree_of_stability:g}", f"{row.control_weight:g}", *(f"{row.radii_m[k]:g}" for k in keys),
          f"{row.score:.2f}", "yes" if row.chosen else "") for row in results.search])
    gains = []
    for run in results.fig5_designed:
        target = run.result.setup.target
        gain = design.designed_gain(target)
        poles = closed_loop_poles(target, gain)
        gains.append((f"50 ohm q{target.quadrant}", ", ".join(f"{k:.4g}" for k in gain),
                      ", ".join(f"{p.real * 1e3:.3f}{p.imag * 1e3:+.3f}j" for p in poles)))
    return ("### Designed gain: the search behind its constants\n\n"
            "LQR of the scaled model with a prescribed degree of stability a (control/design.py). Each "
            f"candidate's verified radius about each equilibrium ({probes}); score = sum of "
            f"log10(1 + radius/m). Result: {verdict}.\n\n" + table
            + "\n\n### Designed gain of the Fig. 5 target\n\n"
            + markdown_table(("equilibrium", "K (ohm/m, ohm s/m, ohm/m, ohm s/m)",
                              "closed-loop poles (1e-3 1/s)"), gains))


def _family_table(results: DesignResults) -> str:
    by_key = {(f.res_u_ohm, f.quadrant, f.gain): f.radius_m for f in results.family}
    res_u = sorted({f.res_u_ohm for f in results.family})
    return ("### Domain of the linear law along the Res_u family (verified radius, m)\n\n"
            "0 m: the centre or the first ring does not settle. At Res_u = 0 the equilibrium sits on the "
            "actuator's bound (Res_u >= 0): every offset that needs less resistance is out of reach.\n\n"
            + markdown_table(("Res_u (ohm)", "q3 paper's poles", "q3 designed", "q4 paper's poles",
                              "q4 designed"),
                             [(f"{r:g}", *(f"{by_key[(r, q, g)]:g}" for q in (3, 4)
                                           for g in ("poles", "designed"))) for r in res_u]))


def _comparison_table(results: DesignResults) -> str:
    rows = []
    for comparison in results.comparisons:
        for name, run in (("FL", comparison.feedback), ("scheduled", comparison.scheduled)):
            if run is None:
                rows.append((comparison.label, name, "no schedule", "", "", "", comparison.schedule_error))
                continue
            figures = maneuver_figures(run)
            detail = (f"{len(comparison.stages)} stages: "
                      + " -> ".join(f"{s.equilibrium.res_u_ohm:.4g}" for s in comparison.stages) + " ohm"
                      if name == "scheduled" else "")
            rows.append((comparison.label, name, _number(figures.arrival_time_s, ".0f"),
                         _number(figures.y_peak_to_peak_after_arrival_m),
                         _number(figures.res_total_min_ohm), _number(figures.current_max_abs_a, ".2f"),
                         detail or (run.metrics.failure or "")))
    return ("### Scheduled (designed gains) vs feedback linearization\n\n"
            "Arrival: the first time after which |x_A - x_A*| <= 1 m for the rest of the run. FL runs last "
            "the maneuver time + 30,000 s, scheduled ones 100,000 s.\n\n"
            + markdown_table(("maneuver", "law", "arrival (s)", "y p2p after arrival (m)", "min Res (ohm)",
                              "max |I| (A)", "stages / failure"), rows))


def _current_table(results: DesignResults) -> str:
    rows = []
    for label, run in results.current_runs.items():
        peak = run.result.summary()["current_max_abs_a"]
        cells = []
        for limit in CURRENT_LIMITS_A:
            limited = results.limited_runs[(label, limit)]
            summary = limited.result.summary()
            arrived = limited.metrics.converged or limited.metrics.settled
            cells.append(("arrives" if arrived else "fails")
                         + f" ({summary['current_limited_count']} limited steps)")
        rows.append((label, f"{peak:.2f}", *cells))
    return ("### Current the paper's maneuvers need, and which a current limit forbids\n\n"
            "`tether.max_current_a`: the laws never command Res < |EMF| / I_max; 'arrives' = converged "
            "(FL, hybrid) or settled (linear).\n\n"
            + markdown_table(("maneuver", "peak |I| (A)",
                              *(f"|I| <= {limit:g} A" for limit in CURRENT_LIMITS_A)), rows))
