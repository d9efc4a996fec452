"""A campaign's figures: the outcome over the grid axes, histograms of the dispersed outcomes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from edt_tether.campaign.spec import CampaignSpec

#: Outcomes shown as histograms when a campaign has samples: column -> axis label.
HISTOGRAMS = {
    "final_error_m": "final distance to the target (m)",
    "y_peak_to_peak_after_maneuver_m": "y_A peak-to-peak after the maneuver (m)",
    "res_total_min_ohm": "smallest applied Res_total (ohm)",
    "current_max_abs_a": "largest |I| (A)",
}


def draw(spec: CampaignSpec, out: Path) -> list[Path]:
    """``grid.png`` (if the SPEC has a grid) and ``histograms.png`` (if it has samples)."""
    import matplotlib

    matplotlib.use("Agg")
    import pyarrow.parquet as pq

    table = pq.read_table(out / "results.parquet").to_pydict()
    written = []
    if spec.grid:
        written.append(_grid(spec, table, out / "grid.png"))
    if spec.draws:
        written.append(_histograms(spec, table, out / "histograms.png"))
    return written


def _grid(spec: CampaignSpec, table: dict, path: Path) -> Path:
    """Fraction of converged cases over the first two grid axes (a line for one axis)."""
    import matplotlib.pyplot as plt

    keys = [key for key, _ in spec.grid[:2]]
    axes_values = [list(values) for _, values in spec.grid[:2]]
    converged = np.asarray(table["converged"], dtype=float)
    index = [[values.index(v) for v in table[key]] for key, values in zip(keys, axes_values, strict=True)]
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    if len(keys) == 1:
        fraction = [converged[np.asarray(index[0]) == i].mean() for i in range(len(axes_values[0]))]
        ax.plot(range(len(axes_values[0])), fraction, "o-")
        ax.set_xticks(range(len(axes_values[0])), [str(v) for v in axes_values[0]], rotation=45)
        ax.set_xlabel(keys[0])
        ax.set_ylabel("fraction converged")
        ax.set_ylim(-0.05, 1.05)
    else:
        grid = np.full((len(axes_values[1]), len(axes_values[0])), np.nan)
        for i in range(len(axes_values[0])):
            for j in range(len(axes_values[1])):
                mask = (np.asarray(index[0]) == i) & (np.asarray(index[1]) == j)
                grid[j, i] = converged[mask].mean() if mask.any() else np.nan
        image = ax.imshow(grid, origin="lower", vmin=0.0, vmax=1.0, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(axes_values[0])), [str(v) for v in axes_values[0]], rotation=45)
        ax.set_yticks(range(len(axes_values[1])), [str(v) for v in axes_values[1]])
        ax.set_xlabel(keys[0])
        ax.set_ylabel(keys[1])
        fig.colorbar(image, ax=ax, label="fraction converged")
    ax.set_title(f"{spec.cases} cases: converged over the grid")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _histograms(spec: CampaignSpec, table: dict, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(8.0, 6.0), layout="constrained")
    for ax, (column, label) in zip(axes.ravel(), HISTOGRAMS.items(), strict=True):
        values = np.asarray([v for v in table[column] if v is not None], dtype=float)
        values = values[np.isfinite(values)]
        if values.size:
            ax.hist(values, bins=40, color="tab:blue", alpha=0.8)
        ax.set_xlabel(label)
        ax.set_ylabel("cases")
    fig.suptitle(f"{spec.cases} cases, {len(spec.draws)} dispersed key(s): "
                 + ", ".join(d.key for d in spec.draws))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
