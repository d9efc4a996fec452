"""Claim types of the reproduction report: one :class:`Claim` per row of REPORT.md, its verdicts,
tolerances, the pure claim functions that turn computed numbers into a row, and the table.

Verdicts:
- ``reproduced``: our value is within the stated tolerance of the paper's, or the qualitative
  outcome is the same;
- ``differs``: the qualitative outcome is the same, the number is outside the tolerance;
- ``not reproduced``: our outcome is the opposite of the paper's;
- ``not reproducible``: the paper's statement cannot be evaluated with its model as published.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from edt_tether.analysis.maneuvers import RunMetrics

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
