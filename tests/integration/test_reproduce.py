"""The report machinery of `edt reproduce`: claim verdicts, the Markdown table, the progress bar.

The full reproduction takes minutes, so the claim functions are tested on hand-made inputs whose
verdicts are known, plus one claim on a real equilibrium against the paper's numbers.
"""

from __future__ import annotations

import gc
import io
import math
import os

import pytest
from edt_tether.analysis import claims as rep
from edt_tether.analysis import reproduce as reproduce_module
from edt_tether.analysis.maneuvers import RunMetrics
from edt_tether.analysis.progress import Progress
from edt_tether.model.equilibria import equilibrium_in_quadrant
from edt_tether.model.parameters import TetherParameters

from edt_tether import cli

#: Paper, Appendix: Res_i = resistivity L / area of a 1 mm radius aluminium wire.
RES_I_OHM = 27.4e-9 * 5000.0 / (math.pi * 1.0e-6)

#: Sec. IV of the paper: the Res_u = 10 ohm equilibrium at m_A = 30 kg (quadrant 4).
PAPER_RES10_M = (1153.0, -3597.0)


def metrics(converged: bool = True, p2p_m: float = 35.0, min_commanded_ohm: float = 60.0,
            feasible: bool = True, ok: bool = True, failure: str | None = None) -> RunMetrics:
    return RunMetrics(ok=ok, failure=failure, settled=False, converged=converged, final_error_m=1.0,
                      y_peak_to_peak_after_maneuver_m=p2p_m, res_total_min_ohm=min_commanded_ohm,
                      res_total_commanded_min_ohm=min_commanded_ohm, res_u_feasible=feasible,
                      max_y_excursion_m=100.0)


def test_claim_rejects_an_unknown_verdict() -> None:
    with pytest.raises(ValueError, match="verdict 'ok' must be one of"):
        rep.Claim("x", "Fig. 1", "a", "b", "c", "ok")


def test_equilibrium_claim_on_the_real_res10_equilibrium() -> None:
    equilibrium = equilibrium_in_quadrant(10.0, 4)
    claim = rep.equilibrium_claim("eq", "Sec. IV", PAPER_RES10_M, (equilibrium.x_m, equilibrium.y_m))
    distance = math.hypot(equilibrium.x_m - PAPER_RES10_M[0], equilibrium.y_m - PAPER_RES10_M[1])
    assert distance <= 5.0
    assert claim.verdict == rep.REPRODUCED
    assert claim.difference == f"{distance:.1f} m"
    assert claim.paper == "(1153, -3597) m"


def test_res_i_claim_matches_the_appendix_formula() -> None:
    ours_ohm = TetherParameters().inherent_resistance_ohm
    claim = rep.value_claim("res_i", "App.", "around 43 ohm", 43.0, ours_ohm, "ohm", 1.0, digits=2)
    assert claim.ours == f"{RES_I_OHM:.2f} ohm"
    assert claim.verdict == rep.REPRODUCED


def test_equilibrium_claim_outside_tolerance_differs_with_reason() -> None:
    claim = rep.equilibrium_claim("eq", "Sec. IV", (1153.0, -3597.0), (1153.0 + 3.0, -3597.0 - 4.01),
                                  reason="field model")
    assert claim.verdict == rep.DIFFERS
    assert claim.difference == "5.0 m"
    assert claim.reason == "field model"


def test_value_claim_tolerance_is_inclusive() -> None:
    assert rep.value_claim("r", "App.", "around 43", 43.0, 44.0, "ohm", 1.0).verdict == rep.REPRODUCED
    claim = rep.value_claim("r", "App.", "around 43", 43.0, 44.5, "ohm", 1.0, reason="why")
    assert (claim.verdict, claim.difference, claim.reason) == (rep.DIFFERS, "+1.5 ohm", "why")


@pytest.mark.parametrize(("run", "verdict"), [
    (metrics(p2p_m=35.0 * 1.24), rep.REPRODUCED),
    (metrics(p2p_m=35.0 * 0.70), rep.DIFFERS),
    (metrics(converged=False, ok=False, failure="diverged"), rep.NOT_REPRODUCED),
])
def test_peak_to_peak_claim_verdicts(run: RunMetrics, verdict: str) -> None:
    claim = rep.peak_to_peak_claim("fig8", "Fig. 8", 35.0, run, reason="gains unknown")
    assert claim.verdict == verdict
    assert (claim.reason == "") == (verdict == rep.REPRODUCED)


def test_peak_to_peak_claim_reports_the_ratio() -> None:
    claim = rep.peak_to_peak_claim("fig9", "Fig. 9", 1000.0, metrics(p2p_m=232.0), reason="r")
    assert claim.difference == "-768.0 m (x0.23)"


def test_resistance_positivity_needs_every_command_feasible() -> None:
    good = rep.resistance_positivity_claim("p", "Fig. 8", metrics(min_commanded_ohm=53.6), RES_I_OHM)
    assert good.verdict == rep.REPRODUCED
    assert good.difference == f"{53.6 - RES_I_OHM:+.1f} ohm vs Res_i"
    bad = rep.resistance_positivity_claim("p", "Fig. 5", metrics(min_commanded_ohm=-41.8, feasible=False),
                                          RES_I_OHM, reason="gain")
    assert bad.verdict == rep.NOT_REPRODUCED
    assert "-41.8 ohm" in bad.ours


def test_widths_same_claim() -> None:
    labels = ("xA10", "xA30", "xA50")
    same = rep.widths_same_claim("w", "Fig. 7", (1000.0, 1050.0, 1090.0), (1.0, 2.0, 3.0), labels, "r")
    assert same.verdict == rep.REPRODUCED
    only_free = rep.widths_same_claim("w", "Fig. 7", (441.0, 932.0, 1265.0), (1366.0, 1390.0, 1265.0),
                                      labels, "r")
    assert only_free.verdict == rep.DIFFERS
    assert only_free.difference == "max/min 2.87 (Res_u >= 0)"
    clamped = (441.0, 932.0, 1265.0)
    neither = rep.widths_same_claim("w", "Fig. 7", clamped, clamped, labels, "r")
    assert neither.verdict == rep.NOT_REPRODUCED


def test_decreasing_claim() -> None:
    labels = ("a", "b", "c")
    assert rep.decreasing_claim("d", "Fig. 7", "p", labels, (3.0, 2.0, 1.0), "m").verdict == rep.REPRODUCED
    mostly = rep.decreasing_claim("d", "Fig. 7", "p", labels, (3.0, 3.5, 1.0), "m", "grid")
    assert (mostly.verdict, mostly.difference) == (rep.DIFFERS, "1 non-decreasing step(s)")
    rising = rep.decreasing_claim("d", "Fig. 7", "p", labels, (1.0, 2.0, 3.0), "m")
    assert rising.verdict == rep.NOT_REPRODUCED


def test_domain_trend_claim() -> None:
    labels = ("10 ohm", "50 ohm", "120 ohm")
    angles = (72.0, 41.0, 24.0)
    peak_at_diagonal = rep.domain_trend_claim("l", "Sec. IV", labels, angles, (10.0, 300.0, 1.0))
    assert peak_at_diagonal.verdict == rep.REPRODUCED
    peak_elsewhere = rep.domain_trend_claim("l", "Sec. IV", labels, angles, (300.0, 10.0, 1.0))
    assert peak_elsewhere.verdict == rep.DIFFERS
    assert peak_elsewhere.difference == "largest domain at 10 ohm (72 deg), not at 50 ohm"
    grows = rep.domain_trend_claim("l", "Sec. IV", labels, angles, (300.0, 10.0, 100.0))
    assert grows.verdict == rep.NOT_REPRODUCED


def test_render_table_has_one_row_per_claim_and_escapes_pipes() -> None:
    claims = [rep.Claim("a", "Fig. 3", "|I| = 0", "b", "c", rep.REPRODUCED),
              rep.Claim("b", "Fig. 5", "p", "o", "d", rep.NOT_REPRODUCED, "reason")]
    lines = rep.render_table(claims).splitlines()
    assert len(lines) == 2 + len(claims)
    assert lines[2].startswith("| `a` | Fig. 3 | \\|I\\| = 0 |")
    assert lines[3].endswith("| **not reproduced** | reason |")
    assert all(line.count(" | ") == 6 for line in lines[2:])


def test_cli_prints_each_verdict_and_the_report_path(monkeypatch: pytest.MonkeyPatch, tmp_path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    seen = {}

    def fake(out, quick, progress, threads):
        seen.update(out=out, quick=quick, progress=progress, threads=threads)
        return [rep.Claim("res_i", "App.", "p", "o", "d", rep.REPRODUCED)]

    monkeypatch.setattr(reproduce_module, "reproduce", fake)
    assert cli.main(["reproduce", "--out", str(tmp_path), "--quick", "--no-progress"]) == 0
    cores = len(os.sched_getaffinity(0))
    assert seen == {"out": tmp_path, "quick": True, "progress": False, "threads": cores}
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["reproduced", "res_i"]
    assert lines[-1] == f"wrote {tmp_path / 'REPORT.md'}"
    assert cli.main(["reproduce", "--out", str(tmp_path), "--threads", "1"]) == 0
    assert seen["threads"] == 1


def test_cli_rejects_a_bad_thread_count(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exited:
        cli.main(["reproduce", "--out", str(tmp_path), "--threads", "0"])
    assert exited.value.code == 2
    assert "threads" in capsys.readouterr().err


def test_progress_logs_quarters_on_a_pipe_and_nothing_when_disabled() -> None:
    stream = io.StringIO()
    with Progress(8, "sweep", stream=stream) as bar:
        for _ in range(8):
            bar.advance()
    lines = stream.getvalue().splitlines()
    assert [line.split("]")[1].split()[0] for line in lines] == ["2/8", "4/8", "6/8", "8/8"]
    assert lines[-1].startswith("sweep") and "[" + "#" * 30 + "]" in lines[-1]
    quiet = io.StringIO()
    with Progress(8, "sweep", enabled=False, stream=quiet) as bar:
        bar.advance(8)
    assert quiet.getvalue() == ""


def test_reproduce_leaves_the_garbage_collector_as_it_found_it(monkeypatch: pytest.MonkeyPatch,
                                                               tmp_path) -> None:
    """The sweeps pause the cyclic GC and freeze their results; a failed run must undo both."""
    def failing(quick, progress):
        assert not gc.isenabled()  # paused during the sweeps
        raise RuntimeError("stage failed")

    monkeypatch.setattr(reproduce_module, "run_all", failing)
    assert gc.isenabled() and gc.get_freeze_count() == 0
    with pytest.raises(RuntimeError, match="stage failed"):
        reproduce_module.reproduce(tmp_path, quick=True, progress=False, threads=2)
    assert gc.isenabled()
    assert gc.get_freeze_count() == 0
