"""Plots of the controller-design results: attraction maps, the family of domains, scheduled
vs feedback-linearization maneuvers (PNG, Agg backend). No computation happens here."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from edt_tether.analysis.figures import _figure, _save, _styled
from edt_tether.control import domain

#: Colour of each verdict kind on a map.
KIND_COLOURS = {domain.SETTLED: "#2ca02c", domain.ACTUATOR_RANGE: "#ff7f0e", domain.NOT_SETTLED: "#9467bd",
                domain.DIVERGED: "#d62728", domain.MODEL_EVENT: "#7f7f7f"}
_AXIS_LABELS = {"dx_m": r"$\delta x_A$ (m)", "dy_m": r"$\delta y_A$ (m)",
                "dx_dot_m_s": r"$\dot x_A$ (m/s)", "dy_dot_m_s": r"$\dot y_A$ (m/s)"}


def _draw_cells(ax: Any, attraction: Any, marker_size: float) -> None:
    kinds = np.asarray(attraction.kinds)
    for kind, colour in KIND_COLOURS.items():
        chosen = kinds == kind
        if np.any(chosen):
            # the plane's first key is drawn vertically, like x_A along e_r in the other figures
            ax.scatter(attraction.second[chosen], attraction.first[chosen], s=marker_size, marker="s",
                       color=colour, label=f"{kind} ({int(np.sum(chosen))})", linewidths=0)


@_styled
def attraction_map(attraction: Any, path: Path) -> Path:
    """One map: a square per cell, coloured by its verdict kind; the largest settled radius."""
    fig = _figure(6.0, 5.4)
    ax = fig.subplots()
    request = attraction.request
    _draw_cells(ax, attraction, (300.0 / request.resolution) ** 2)
    radius = attraction.largest_settled_radius_m()
    first, second = attraction.columns
    if radius > 0.0:
        angle = np.linspace(0.0, 2.0 * np.pi, 200)
        scale = attraction.omega_rad_s if second.endswith("_m_s") else 1.0
        ax.plot(radius * scale * np.cos(angle), radius * np.sin(angle), "k--", lw=1,
                label=f"largest settled radius {radius:.3g} m")
    ax.set_xlabel(_AXIS_LABELS[second])
    ax.set_ylabel(_AXIS_LABELS[first])
    ax.set_title(f"linear law ({request.gain} gain) about Res_u = {request.res_u_ohm:g} ohm, "
                 f"q{request.quadrant}: {attraction.settled_fraction:.0%} settle", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


@_styled
def attraction_family(radii: Mapping[tuple[str, int], Sequence[tuple[float, float]]], path: Path) -> Path:
    """Largest settled radius along the Res_u family: one line per (gain, quadrant)."""
    fig = _figure(6.8, 4.2)
    ax = fig.subplots()
    styles = {"poles": "o--", "designed": "s-"}
    for (gain, quadrant), points in radii.items():
        res_u = [p[0] for p in points]
        radius = [max(p[1], 0.5) for p in points]
        ax.semilogy(res_u, radius, styles.get(gain, "o-"), label=f"{gain} gain, quadrant {quadrant}")
    ax.axhline(0.5, color="k", lw=0.6)
    ax.set_xlabel("Res_u of the equilibrium (ohm)")
    ax.set_ylabel("verified radius, attraction probes (m)")
    ax.set_title("Domain of attraction of the linear law along the Res_u family (0.5 m: none)", fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, path)


@_styled
def maneuver_comparison(pairs: Sequence[tuple[str, Any, Any]], path: Path) -> Path:
    """x_A and y_A from the target, scheduled vs FL, one column per maneuver."""
    fig = _figure(3.4 * len(pairs), 5.0)
    axes = fig.subplots(2, len(pairs), squeeze=False)
    for column, (label, scheduled, feedback) in enumerate(pairs):
        for run, name in ((feedback, "FL"), (scheduled, "scheduled")):
            target = run.result.setup.target
            t_ks = run.time_s / 1000.0
            axes[0, column].plot(t_ks, run.states[:, 0] - target.x_m, lw=1.1, label=name)
            axes[1, column].plot(t_ks, run.states[:, 2] - target.y_m, lw=1.1, label=name)
        axes[0, column].set_title(label, fontsize=8)
        axes[1, column].set_xlabel("t (ks)")
    axes[0, 0].set_ylabel(r"$x_A - x_A^*$ (m)")
    axes[1, 0].set_ylabel(r"$y_A - y_A^*$ (m)")
    axes[0, 0].legend(fontsize=7)
    return _save(fig, path)
