"""edt reproduce, stage by stage, on the quick sweeps: each stage's numbers, the paper's claims,
the design rows, the figures and the report writer (a key error in the prose shows here, not
after a full run)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from edt_tether.analysis import claims as rep
from edt_tether.analysis import design_study, paper_claims, report, report_figures, stages
from edt_tether.control import design

#: Sec. IV of the paper: the equilibria of Res_u = 10 and 50 ohm (q4).
PAPER_EQUILIBRIA_M = {10.0: (1153.0, -3597.0), 50.0: (3434.0, -3026.0)}


@pytest.fixture(scope="module")
def results() -> stages.Results:
    return stages.run_all(quick=True, progress=False)


@pytest.fixture(scope="module")
def written(results, tmp_path_factory) -> tuple[Path, list[rep.Claim], str]:
    out = tmp_path_factory.mktemp("report")
    built = paper_claims.build_claims(results)
    paths = report_figures.draw_figures(results, out)
    text = report.write_report(out, results, built, paths, 12.0).read_text(encoding="utf-8")
    return out, built, text


def test_equilibria_stage(results) -> None:
    for res_u, xy in PAPER_EQUILIBRIA_M.items():
        eq = results.equilibria_q4[res_u]
        assert math.dist((eq.x_m, eq.y_m), xy) < 5.0
    assert len(results.family_res_q4.members) == len(results.family_res_q3.members) == 31
    assert len(results.fig3.equilibria) == 2


def test_paper_maneuvers_stage(results) -> None:
    m = results.maneuvers
    assert not m.fig5.metrics.settled and m.fig5.metrics.res_total_commanded_min_ohm < 0.0
    assert all(run.metrics.settled for run in m.fig6)
    assert all(run.metrics.converged for run in m.fl.values())
    assert m.hybrid.result.hybrid_switch_time_s is not None
    assert all(not run.metrics.ok for run in m.cross_quadrant)
    assert m.quadratic_off is None  # the quick run skips it


def test_sweep_stages(results) -> None:
    assert len(results.poles) == len(stages.sweeps.pole_search_sets(True))
    assert [c.res_u_ohm for c in results.attraction] == [10.0, 50.0, 120.0]
    assert results.attraction[0].settled_offset_m >= results.attraction[-1].settled_offset_m
    assert set(results.fig7) == {True, False} and len(results.fig7[True]) == 6
    assert len(results.gain_rows) == 6 and len(results.trend_rows) == 2


def test_design_stages(results) -> None:
    d = results.design
    assert d is not None
    assert [row for row in d.search if row.chosen]  # the code's constants are among the candidates
    best = max(d.search, key=lambda row: row.score)
    assert best.score >= max(row.score for row in d.search)
    radii = {(f.res_u_ohm, f.quadrant, f.gain): f.radius_m for f in d.family}
    assert radii[(0.0, 4, "designed")] == 0.0  # on the actuator's bound
    assert radii[(120.0, 4, "designed")] > radii[(120.0, 4, "poles")]
    assert all(run.metrics.settled and run.metrics.res_u_feasible for run in d.fig5_designed)
    assert [c.scheduled is not None for c in d.comparisons] == [True] * len(d.comparisons)
    assert {label for label, _ in d.limited_runs} == set(d.current_runs)
    assert len(results.maps) == 2 and {m.request.gain for m in results.maps} == {"poles", "designed"}


def test_claims_keep_their_verdicts(written) -> None:
    _, built, _ = written
    verdicts = {c.claim_id: c.verdict for c in built}
    assert len(built) == 32
    assert verdicts["eq_res10_q4"] == verdicts["eq_res50_q4"] == rep.REPRODUCED
    assert verdicts["fig5_converges"] == verdicts["fig6_fails"] == rep.NOT_REPRODUCED
    assert verdicts["fig8_res_positive"] == verdicts["hybrid_reduces_oscillation"] == rep.REPRODUCED


def test_design_rows_have_commands(results) -> None:
    rows = design_study.design_claims(results.design, results.tether.inherent_resistance_ohm)
    ids = [claim.claim_id for claim, _ in rows]
    assert ids == ["designed_gain_fig5", "designed_gain_near_vertical", "gain_scheduling_maneuvers",
                   "current_limit_maneuvers"]
    assert all(command.startswith("edt ") for _, command in rows)
    assert rows[0][0].verdict == rep.REPRODUCED


def test_report_has_every_claim_figure_and_section(written) -> None:
    out, built, text = written
    for claim in built:
        assert f"| `{claim.claim_id}` |" in text
    for name in ("designed_gain_fig5", "gain_scheduling_maneuvers", "current_limit_maneuvers"):
        assert f"| `{name}` |" in text
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert set(linked) == {p.name for p in out.glob("*.png")}
    assert {"fig5_designed.png", "attraction_family.png", "scheduled_vs_fl.png",
            "attraction_designed.png"} <= set(linked)
    assert all((out / name).read_bytes()[:4] == b"\x89PNG" for name in linked)
    for heading in ("## Beyond the paper: controller design", "## Where we differ, and why",
                    "### Scheduled (designed gains) vs feedback linearization",
                    "### Current the paper's maneuvers need"):
        assert heading in text
    assert "in 12 s wall time" in text
    chosen = f"| {design.DEGREE_OF_STABILITY:g} | {design.CONTROL_WEIGHT:g} |"
    assert "a (x w) | rho" in text and chosen in text
    # every table row has as many cells as its header
    for block in re.findall(r"((?:^\|.*\|\n)+)", text, flags=re.M):
        counts = {len(re.split(r"(?<!\\)\|", line)) for line in block.splitlines()}
        assert len(counts) == 1, block[:200]


def test_figures_drawn_by_two_processes_are_the_same_files(results, written, tmp_path) -> None:
    """draw_figures(..., processes=2) forks workers that draw the same PNGs as one process."""
    one_process, _, _ = written
    paths = report_figures.draw_figures(results, tmp_path, processes=2)
    expected = [job.args[-1].name for job in report_figures.figure_jobs(results, tmp_path)]
    assert [p.name for p in paths] == expected
    assert set(expected) == {p.name for p in one_process.glob("*.png")} and len(expected) >= 15
    for path in paths:
        assert path.read_bytes() == (one_process / path.name).read_bytes(), path.name
