"""The figures of REPORT.md: which are drawn, from what, and their captions."""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

from edt_tether.analysis import design_figures, figures
from edt_tether.analysis.paper_claims import PAPER_PEAK_TO_PEAK_M
from edt_tether.analysis.stages import Results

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
    "fig5_designed": "the Fig. 5 maneuver (linear law about 50 ohm from the 10 ohm equilibrium) with the "
                     "designed gain, quadrants 4 and 3, Res_u >= 0 enforced.",
    "attraction_poles": "attraction map (xy offsets) of the linear law with the paper's poles about "
                        "Res_u = 120 ohm, q4 (`edt attraction --res-u 120 --quadrant 4 --extent 200`).",
    "attraction_designed": "the same map with the designed gain (`--linear-gain designed`).",
    "attraction_family": "verified radius of the linear law (attraction probes, rings of 5-500 m) along "
                         "the Res_u family, both quadrants, paper's poles and designed gain.",
    "scheduled_vs_fl": "x_A and y_A from the target: feedback linearization vs the scheduled law "
                       "(designed gains) on the maneuvers of the comparison table.",
}
FIG4A_SHOWN_OHM = (0.0, 10.0, 30.0, 50.0, 100.0, 150.0, 200.0, 300.0)
FIG4B_SHOWN_KG = (30.0, 60.0, 90.0, 150.0, 210.0, 300.0)


#: One figure to draw: a call of a plotting function that returns the PNG's path.
FigureJob = Callable[[], Path]


def draw_figures(r: Results, out: Path, processes: int = 1) -> list[Path]:
    """Every PNG of the report, in ``out``, drawn by ``processes`` processes (see :func:`draw_jobs`)."""
    return draw_jobs(figure_jobs(r, out), processes)


def figure_jobs(r: Results, out: Path) -> list[FigureJob]:
    """The report's figures, in the report's order, each as a call that draws it."""
    m = r.maneuvers
    jobs = [
        partial(figures.fig3, r.fig3, out / "fig3.png"),
        partial(
            figures.fig4,
            r.family_res_q4,
            FIG4A_SHOWN_OHM,
            "ohm",
            "Fig. 4a: Res_u family (m_A = 30 kg, q4)",
            out / "fig4a.png",
        ),
        partial(
            figures.fig4,
            r.family_mass_q4, FIG4B_SHOWN_KG, "kg", "Fig. 4b: m_A family (Res_u = 0, q4)", out / "fig4b.png"
        ),
        partial(
            figures.time_series,
            [m.fig5],
            "Fig. 5: linear law about 50 ohm from the 10 ohm equilibrium (q4), Res_u >= 0",
            out / "fig5.png",
        ),
        partial(figures.pole_search, r.poles, out / "fig5_pole_search.png"),
        partial(
            figures.time_series,
            m.fig6, "Fig. 6: linear law about 120 ohm, 1 m e_r offset", out / "fig6.png", relative=True
        ),
        partial(figures.fig7, r.fig7[True], r.fig7[False], out / "fig7.png"),
        partial(figures.time_series, [m.fl["fig8"]], "Fig. 8: FL 10 -> 50 ohm (q3), 30,000 s",
                out / "fig8.png"),
        partial(figures.time_series, [m.fl["fig9"]], "Fig. 9: FL 10 -> 50 ohm (q3), 12,000 s",
                out / "fig9.png"),
        partial(figures.time_series, [m.fl["fig10"]], "Fig. 10: FL 10 -> 300 ohm (q4), 30,000 s",
                out / "fig10.png"),
        partial(
            figures.fl_trend,
            r.trend_rows,
            {30000.0: PAPER_PEAK_TO_PEAK_M["fig8"], 12000.0: PAPER_PEAK_TO_PEAK_M["fig9"]},
            out / "fl_amplitude_vs_maneuver_time.png",
        ),
        partial(
            figures.time_series,
            m.cross_quadrant, "FL across quadrants (Sec. V): 10 ohm -> 50 ohm", out / "cross_quadrant.png"
        ),
        partial(
            figures.time_series,
            [m.fl["fig8"], m.hybrid],
            "Fig. 8 maneuver: FL vs hybrid (FL, then linear)",
            out / "fig8_hybrid.png",
        ),
    ]
    return jobs + _design_figure_jobs(r, out)


def _design_figure_jobs(r: Results, out: Path) -> list[FigureJob]:
    """The figures of the design study (none if it did not run)."""
    if r.design is None:
        return []
    design = r.design
    radii: dict[tuple[str, int], list[tuple[float, float]]] = {}
    for member in design.family:
        radii.setdefault((member.gain, member.quadrant), []).append((member.res_u_ohm, member.radius_m))
    pairs = [(c.label, c.scheduled, c.feedback) for c in design.comparisons if c.scheduled is not None]
    jobs = [partial(figures.time_series, design.fig5_designed,
                    "Fig. 5 maneuver with the designed gain (Res_u >= 0)", out / "fig5_designed.png")]
    for example in r.maps:
        jobs.append(partial(design_figures.attraction_map, example,
                            out / f"attraction_{example.request.gain}.png"))
    jobs.append(partial(design_figures.attraction_family, radii, out / "attraction_family.png"))
    if pairs:
        jobs.append(partial(design_figures.maneuver_comparison, pairs, out / "scheduled_vs_fl.png"))
    return jobs


#: The jobs of the running :func:`draw_jobs`, which its forked workers inherit (nothing of the
#: results is pickled; a worker gets a job's index and returns the path).
_PENDING: list[FigureJob] = []


def _draw_pending(index: int) -> Path:
    return _PENDING[index]()


def draw_jobs(jobs: Sequence[FigureJob], processes: int = 1) -> list[Path]:
    """Run every job, on ``processes`` forked processes if more than one (where fork exists).

    Each figure is drawn by the same code on its own Agg canvas either way, so the PNGs are the
    same files; the report's ~20 figures take ~4.5 s in one process here.
    """
    if processes <= 1 or len(jobs) <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [job() for job in jobs]
    _PENDING[:] = jobs
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(min(processes, len(jobs)), mp_context=context) as pool:
            futures = [pool.submit(_draw_pending, index) for index in range(len(jobs))]
            return [future.result() for future in futures]
    finally:
        _PENDING.clear()
