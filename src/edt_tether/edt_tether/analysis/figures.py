"""Plotting of the reproduced figures (PNG, Agg backend). No computation happens here.

Figures are drawn on explicit Agg canvases (no pyplot). Positions are drawn as the paper's
orbital frame: y_A (along e_theta) horizontally and x_A (along e_r, away from the Earth)
vertically, with equal axis scales so that arcs keep their shape.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from edt_tether.analysis.maneuvers import Run, SensitivityRow
from edt_tether.analysis.sweeps import EquilibriumFamily, Fig3Result, PhasePortrait, PoleTrial
from edt_tether.control.feedback_linearization import OPEN_CIRCUIT_RES_U_OHM
from edt_tether.model.equilibria import Equilibrium

#: Resolution of every PNG (dots per inch); with the sizes below each file is ~50-100 KB.
DPI = 90
_TIME_SERIES_SIZE_IN = (7.0, 6.6)
_ARC_POINTS = 60
#: Commanded resistances below this are drawn at it (ohm).
_COMMANDED_FLOOR_OHM = -500.0
#: Samples of each Fig. 7 trajectory that are drawn (see :func:`fig7`).
FIG7_DRAWN_SAMPLES = 1000
#: At most about this many trajectories a side are drawn per Fig. 7 panel.
FIG7_MAX_DRAWN_PER_SIDE = 6
_STYLE = {"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "legend.fontsize": 8}


def _styled(function: Callable[..., Path]) -> Callable[..., Path]:
    """Run a plotting function under the report's rc style without touching global state."""
    @functools.wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Path:
        with matplotlib.rc_context(_STYLE):
            return function(*args, **kwargs)
    return wrapper


def _figure(width_in: float, height_in: float) -> Figure:
    """A figure on an explicit Agg canvas: no pyplot, so no global backend switch."""
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def tether_arc_m(equilibrium: Equilibrium, points: int = _ARC_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of the circular tether arc from B (origin) to A (m).

    The arc has half-angle alpha over the chord p_AB; its tangent at A is
    u_hat = cos(alpha) p_hat + sin(alpha) sgn(I) q_hat with q_hat = (-y, x)/r (Eqs. 12, 18-19),
    so the arc bulges to the -sgn(I) q_hat side of the chord with sagitta R_t (1 - cos alpha).
    """
    x_a, y_a, alpha = equilibrium.x_m, equilibrium.y_m, equilibrium.alpha_rad
    chord = math.hypot(x_a, y_a)
    p_hat = np.array([x_a, y_a]) / chord
    q_hat = np.array([-y_a, x_a]) / chord
    side = math.copysign(1.0, equilibrium.current_a)
    radius = chord / (2.0 * math.sin(alpha))
    centre = 0.5 * chord * p_hat + side * radius * math.cos(alpha) * q_hat
    phi = np.linspace(-alpha, alpha, points)
    curve = centre[:, None] + radius * (-side * np.outer(q_hat, np.cos(phi)) + np.outer(p_hat, np.sin(phi)))
    return curve[0], curve[1]


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path


def _frame_axes(ax: Any, title: str) -> None:
    ax.plot([0.0], [0.0], "ks", markersize=5)
    ax.annotate("B", (0.0, 0.0), textcoords="offset points", xytext=(4, 4))
    ax.set_aspect("equal")
    ax.set_xlabel(r"$y_A$ along $e_\theta$ (m)")
    ax.set_ylabel(r"$x_A$ along $e_r$ (m)")
    ax.set_title(title)


@_styled
def fig3(result: Fig3Result, path: Path) -> Path:
    """Fig. 3 equilibria (m_A = 100 kg, Res_u = 50 ohm) and the degenerate zero-current set."""
    fig = _figure(10.0, 4.6)
    ax, ax_res = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.5, 1]})
    for eq in result.equilibria:
        x, y = tether_arc_m(eq)
        ax.plot(y, x, lw=2, label=f"q{eq.quadrant}: ({eq.x_m:.0f}, {eq.y_m:.0f}) m, unstable={eq.unstable}")
        ax.plot(eq.y_m, eq.x_m, "o", color=ax.lines[-1].get_color())
    length = result.tether.tether_length_m
    r0 = result.tether.orbit_radius_m
    y_circle = np.linspace(-length, length, 200)
    ax.plot(y_circle, -y_circle**2 / (2.0 * r0), "k--", lw=1,
            label=r"B's orbit $R_A = R_0$: EMF = 0, $g$ = 0")
    landings = result.degenerate.landings
    ax.plot([lnd.position_m[1] for lnd in landings], [lnd.position_m[0] for lnd in landings], "rx",
            label="root() from guesses near $e_\\theta$")
    ax.plot([g.guess_m[1] for g in landings], [g.guess_m[0] for g in landings], "r.", alpha=0.5,
            label="guesses")
    theta = np.linspace(-math.pi, math.pi, 200)
    ax.plot(length * np.sin(theta), length * np.cos(theta), color="0.7", lw=0.8, label="|p_AB| = L")
    _frame_axes(ax, f"Fig. 3: m_A = {result.tether.subsatellite_mass_kg:g} kg, "
                    f"Res_u = {result.res_u_ohm:g} ohm")
    ax.legend(loc="lower left", fontsize=7)
    check = result.degenerate
    ax_res.loglog(check.thresholds_a, check.max_residual_m_s2, "o-", label="max |Eq. 22 residual|")
    tension_per_mass = np.asarray(check.max_tension_n) / result.tether.subsatellite_mass_kg
    ax_res.loglog(check.thresholds_a, tension_per_mass, "s--", label="max T / m_A")
    ax_res.set_xlabel("|I| at the point next to the circle (A)")
    ax_res.set_ylabel(r"acceleration (m/s$^2$)")
    ax_res.set_title("Residual next to $R_A = R_0$ as $I \\to 0$")
    ax_res.legend()
    return _save(fig, path)


@_styled
def fig4(family: EquilibriumFamily, shown_values: Sequence[float], unit: str, title: str, path: Path) -> Path:
    """Fig. 4a/4b: tether arcs of selected family members, and the locus of A."""
    fig = _figure(6.4, 6.0)
    ax = fig.subplots()
    positions = family.positions_m()
    ax.plot(positions[:, 1], positions[:, 0], color="0.6", lw=1, label="locus of A")
    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.9, len(shown_values)))
    for value, colour in zip(shown_values, colours, strict=True):
        member = min(family.members, key=lambda m, v=value: abs(m.value - v))
        x, y = tether_arc_m(member.equilibrium)
        ax.plot(y, x, color=colour, lw=1.6, label=f"{member.value:g} {unit}")
        ax.plot(member.equilibrium.y_m, member.equilibrium.x_m, "o", color=colour, markersize=3)
    _frame_axes(ax, title)
    ax.legend(loc="upper left", ncol=2)
    return _save(fig, path)


def _reference_label(run: Run) -> str:
    """The linear law's reference is the target x_A*; the FL law's is the trajectory x_Ad(t)."""
    return r"$x_A^*$" if run.result.setup.scenario.controller == "linear" else r"$x_{Ad}$"


@_styled
def time_series(runs: Sequence[Run], title: str, path: Path, relative: bool = False) -> Path:
    """x_A with x_Ad, y_A and Res_total vs time (Figs. 5, 6, 8-10 layout).

    With ``relative`` the positions are drawn as deviations from the target equilibrium,
    for runs that start 1 m away from it (Fig. 6).
    """
    fig = _figure(*_TIME_SERIES_SIZE_IN)
    ax_x, ax_y, ax_r = fig.subplots(3, 1, sharex=True)
    commanded_labelled = False
    for run in runs:
        t_ks = run.time_s / 1000.0
        target = run.result.setup.target
        x0, y0 = (target.x_m, target.y_m) if relative else (0.0, 0.0)
        label = run.label if len(runs) > 1 else None
        line = ax_x.plot(t_ks, run.states[:, 0] - x0, lw=1.3, label=label)[0]
        ax_x.plot(t_ks, np.asarray(run.result.x_ref_m) - x0, "--", color=line.get_color(), lw=1,
                  label=_reference_label(run) if len(runs) == 1 else None)
        ax_y.plot(t_ks, run.states[:, 2] - y0, color=line.get_color(), lw=1.3)
        if not relative:
            ax_y.axhline(target.y_m, color=line.get_color(), ls=":", lw=1)
        ax_r.plot(t_ks, run.res_total_applied_ohm, color=line.get_color(), lw=1.3,
                  label="applied" if len(runs) == 1 else None)
        commanded = run.res_total_commanded_ohm
        if np.any(commanded < run.res_total_applied_ohm - 1e-6):
            ax_r.plot(t_ks, np.clip(commanded, _COMMANDED_FLOOR_OHM, None), color="tab:red", lw=0.8,
                      alpha=0.7, label=None if commanded_labelled else
                      f"commanded (clipped at {_COMMANDED_FLOOR_OHM:g})")
            commanded_labelled = True
    res_i = runs[0].result.setup.model.inherent_resistance_ohm
    ax_r.axhline(res_i, color="k", ls="--", lw=1, label=f"Res_i = {res_i:.1f} ohm")
    suffix = r" - $x_A^*$" if relative else ""
    ax_x.set_ylabel(f"$x_A${suffix} (m)")
    ax_y.set_ylabel(r"$y_A$" + (r" - $y_A^*$" if relative else "") + " (m)")
    ax_r.set_ylabel("Res = Res_u + Res_i (ohm)")
    ax_r.set_xlabel("time (ks)")
    applied = np.concatenate([r.res_total_applied_ohm for r in runs])
    # The FL law commands OPEN_CIRCUIT_RES_U_OHM when no resistance can give the tension it needs;
    # those samples would flatten the axis, so they are left off scale.
    in_range = applied[applied < 0.1 * OPEN_CIRCUIT_RES_U_OHM]
    top = float(np.percentile(in_range if len(in_range) else applied, 99.5))
    lowest = min(float(np.min(np.clip(r.res_total_commanded_ohm, _COMMANDED_FLOOR_OHM, None))) for r in runs)
    bottom = 1.1 * lowest if lowest < 0.0 else 0.0
    ax_r.set_ylim(bottom, max(top * 1.15, res_i * 1.5))
    ax_x.set_title(title)
    ax_x.legend(loc="best")
    ax_r.legend(loc="best")
    failed = [run for run in runs if run.metrics.failure]
    for row, run in enumerate(failed):
        colour = ax_x.lines[2 * runs.index(run)].get_color()
        ax_x.annotate(f"ends: {run.metrics.failure[:80]}", (0.01, 0.04 + 0.09 * row),
                      xycoords="axes fraction", fontsize=6, color=colour)
    return _save(fig, path)


@_styled
def pole_search(trials: Sequence[PoleTrial], path: Path) -> Path:
    """Fig. 5 investigation: commanded Res at t = 0 and outcome for each pole set."""
    fig = _figure(7.0, 4.2)
    ax = fig.subplots()
    patterns = list(dict.fromkeys(t.pattern.split(" x ")[0] for t in trials))
    markers = dict(zip(patterns, "osD^v", strict=False))
    for trial in trials:
        pattern = trial.pattern.split(" x ")[0]
        colour = "tab:green" if trial.works else ("tab:orange" if trial.metrics.settled else "tab:red")
        ax.plot(-min(trial.poles_per_s) * 1e3, trial.metrics.res_total_commanded_min_ohm, markers[pattern],
                color=colour, markersize=7)
    for pattern, marker in markers.items():
        ax.plot([], [], marker, color="0.4", label=pattern)
    ax.plot([], [], "s", color="tab:green", label="settles, Res >= Res_i throughout")
    ax.plot([], [], "s", color="tab:orange", label="settles, needs Res_u < 0 at times")
    ax.plot([], [], "s", color="tab:red", label="does not settle")
    ax.axhline(trials[0].metrics.res_total_min_ohm, color="k", ls="--", lw=1)
    ax.set_yscale("symlog", linthresh=50.0)
    ax.set_xlabel("fastest closed-loop pole |p| (1e-3 1/s)")
    ax.set_ylabel("min commanded Res (ohm)")
    ax.set_title("Fig. 5 maneuver (10 -> 50 ohm, q4): real pole sets")
    ax.legend(fontsize=7, loc="lower left")
    return _save(fig, path)


def _drawn_magnitudes(trajectories: Sequence[Any]) -> set[float]:
    """|initial offsets| drawn in a Fig. 7 panel: every second one counted from the outermost
    when a side has more than FIG7_MAX_DRAWN_PER_SIDE, so the full run's PNG stays small. The
    widths in the panel titles and the report use all trajectories."""
    magnitudes = sorted({abs(t.offset_m) for t in trajectories})
    return set(magnitudes if len(magnitudes) <= FIG7_MAX_DRAWN_PER_SIDE else magnitudes[::-2])


@_styled
def fig7(portraits: Sequence[PhasePortrait], unclamped: Sequence[PhasePortrait], path: Path) -> Path:
    """Fig. 7: phase plots (y_A - y_A*, y_A_dot) of the internal dynamics, one panel per x_A*.

    Each trajectory is drawn over its first ``FIG7_DRAWN_SAMPLES`` samples (about one and a half
    oscillations at the 10 s control period); its stability is judged over the whole run. Drawing
    all 15 oscillations smears the slowly precessing orbits into bands and triples the file.
    """
    columns = 3
    rows = math.ceil(len(portraits) / columns)
    fig = _figure(10.0, 3.3 * rows)
    axes = fig.subplots(rows, columns, sharex=True, sharey=True, squeeze=False)
    for ax, portrait, free in zip(axes.flat, portraits, unclamped, strict=False):
        drawn = _drawn_magnitudes(portrait.trajectories)
        kept = {id(t) for t in portrait.contiguous_stable() if abs(t.offset_m) in drawn}
        # Without antialiasing the many thin closed curves compress to a third of the size.
        for trajectory in free.contiguous_stable():
            if abs(trajectory.offset_m) in drawn:
                ax.plot(trajectory.y_rel_m[:FIG7_DRAWN_SAMPLES], trajectory.y_dot_m_s[:FIG7_DRAWN_SAMPLES],
                        color="0.8", lw=0.6, antialiased=False)
        for trajectory in portrait.trajectories:
            if id(trajectory) in kept:
                ax.plot(trajectory.y_rel_m[:FIG7_DRAWN_SAMPLES], trajectory.y_dot_m_s[:FIG7_DRAWN_SAMPLES],
                        lw=0.7, antialiased=False)
            elif not trajectory.stable:
                ax.plot(trajectory.offset_m, 0.0, "rx", markersize=4)
        ax.axvline(-portrait.straight_perturbation_m, color="k", ls="--", lw=0.8)
        below, above = portrait.reach_m()
        ax.set_title(f"xA{portrait.res_u_ohm:g}: x* = {portrait.equilibrium.x_m:.0f} m, "
                     f"width {below + above:.0f} m", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(r"$y_A - y_A^*$ (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$\dot y_A$ (m/s)")
    axes.flat[0].plot([], [], "k--", lw=0.8, label="straight tether at x* (Res_u >= 0 runs)")
    axes.flat[0].plot([], [], color="0.8", label="stable only if Res_u < 0 allowed")
    axes.flat[0].plot([], [], "rx", label="unstable start (Res_u >= 0)")
    axes.flat[0].legend(fontsize=6, loc="upper left")
    axes.flat[0].set_xlim(-900.0, 1000.0)
    return _save(fig, path)


@_styled
def fl_trend(trend: Sequence[SensitivityRow], paper_points: dict[float, float], path: Path) -> Path:
    """p2p of y_A after the maneuver vs the maneuver time (Fig. 8 maneuver), per reference."""
    fig = _figure(6.4, 4.0)
    ax = fig.subplots()
    for reference in dict.fromkeys(row.reference for row in trend):
        rows = [row for row in trend if row.reference == reference]
        ax.semilogy([row.maneuver_time_s / 1000.0 for row in rows],
                    [row.metrics.y_peak_to_peak_after_maneuver_m for row in rows], "o-",
                    label=f"ours, {reference} x_Ad")
    ax.semilogy([t / 1000.0 for t in paper_points], list(paper_points.values()), "k*", markersize=10,
                label="paper (Figs. 8, 9)")
    ax.set_xlabel("maneuver time (ks)")
    ax.set_ylabel("y_A peak-to-peak after the maneuver (m)")
    ax.set_title("FL maneuver 10 -> 50 ohm (q3): oscillation vs maneuver time")
    ax.legend()
    return _save(fig, path)
