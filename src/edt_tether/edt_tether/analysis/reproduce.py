"""`edt reproduce`: the paper's figures (Figs. 3-10) as PNG and a claim-by-claim REPORT.md.

The pipeline, one module per concern:

1. :mod:`~edt_tether.analysis.stages`: the sweeps, run once (on the batch engine) into
   :class:`~edt_tether.analysis.stages.Results`;
2. :mod:`~edt_tether.analysis.paper_claims`: the paper's claims from the results, rows of
   :mod:`~edt_tether.analysis.claims` (claim types, verdicts, tolerances, pure claim functions);
3. :mod:`~edt_tether.analysis.design_study`: controller design beyond the paper (designed gains,
   domains along the family, scheduled vs FL maneuvers, current needs), its rows and tables;
4. :mod:`~edt_tether.analysis.report_figures`: the PNGs and their captions;
5. :mod:`~edt_tether.analysis.report`: REPORT.md (tables, prose, supporting numbers).
"""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Iterator
from pathlib import Path

from edt_tether.analysis.claims import Claim
from edt_tether.analysis.paper_claims import build_claims
from edt_tether.analysis.report import REPORT_NAME, write_report
from edt_tether.analysis.report_figures import draw_figures
from edt_tether.analysis.stages import run_all

__all__ = ["REPORT_NAME", "reproduce"]


def reproduce(out: Path, quick: bool = False, progress: bool = True, threads: int = 1) -> list[Claim]:
    """Run the sweeps, write the figures and ``out/REPORT.md``; return the claims.

    ``threads``: threads of the compiled kernels (:func:`edt_tether.batch.kernel_threads`) and
    processes that draw the figures (:func:`~edt_tether.analysis.report_figures.draw_jobs`); the
    results do not depend on it.
    """
    from edt_tether import batch

    started = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        with batch.kernel_threads(threads), _results_out_of_cyclic_gc():
            results = run_all(quick, progress)
        claims = build_claims(results)
        paths = draw_figures(results, out, threads)
        write_report(out, results, claims, paths, time.perf_counter() - started)
    finally:
        gc.unfreeze()
    return claims


@contextlib.contextmanager
def _results_out_of_cyclic_gc() -> Iterator[None]:
    """Pause Python's cyclic garbage collector while the sweeps build their results, then move
    what survives to the permanent generation (``gc.freeze``) for the figures.

    The runs' samples are about a million small tuples and lists; each collection the
    allocations trigger rescans all of them, which cost ~2.5 s of the sweeps and ~1 s of the
    figures here. Reference counting still frees everything that is not a cycle; the cycles
    made meanwhile are collected once at the end. Numbers do not depend on it.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        gc.collect()
        gc.freeze()
        if was_enabled:
            gc.enable()
