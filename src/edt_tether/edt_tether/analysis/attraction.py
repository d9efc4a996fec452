"""Domain-of-attraction maps of the linear law (``edt attraction``), on the campaign engine.

A map is a campaign (:mod:`edt_tether.campaign`): the base scenario is the linear law about one
equilibrium (``from_res_u_ohm = to_res_u_ohm``), the grid two of the initial-condition keys:

- ``xy``: ``initial_offset_m.0``, ``initial_offset_m.1`` (cell columns ``dx_m``, ``dy_m``);
- ``y-ydot``: ``initial_offset_m.1``, ``initial_velocity_m_s.1`` (``dy_m``, ``dy_dot_m_s``);
- ``x-xdot``: ``initial_offset_m.0``, ``initial_velocity_m_s.0`` (``dx_m``, ``dx_dot_m_s``);

so a cell is exactly ``edt simulate --controller linear --from-res-u R --to-res-u R
--initial-offset DX DY [--initial-velocity DXDOT DYDOT]`` and its verdict is
:func:`edt_tether.control.domain.verdict` of that run's summary. An offset axis spans
[-extent, extent] m, a rate axis [-extent w, extent w] m/s (w the orbital rate: the same size
in the weighted norm |dp| + |v| / w that the hybrid and scheduled laws use).

``largest_settled_radius_m``: the largest distance d (in that norm, m) of a settled cell such
that every cell at most d from the equilibrium settled; 0 if the nearest cell did not settle.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from edt_tether.control import domain
from edt_tether.scenario import Scenario

#: plane -> (grid key of axis 1, of axis 2), (cell column names), whether axis 2 is a rate.
PLANES: dict[str, tuple[tuple[str, str], tuple[str, str], bool]] = {
    "xy": (("initial_offset_m.0", "initial_offset_m.1"), ("dx_m", "dy_m"), False),
    "y-ydot": (("initial_offset_m.1", "initial_velocity_m_s.1"), ("dy_m", "dy_dot_m_s"), True),
    "x-xdot": (("initial_offset_m.0", "initial_velocity_m_s.0"), ("dx_m", "dx_dot_m_s"), True),
}
DEFAULT_EXTENT_M = 1000.0
DEFAULT_RESOLUTION = 21
#: Files of ``edt attraction --out DIR``.
PNG_NAME, CELLS_NAME, JSON_NAME = "attraction.png", "cells.parquet", "attraction.json"


@dataclass(frozen=True)
class MapRequest:
    """What a map is of: the linear law about one equilibrium, a plane, a grid."""

    res_u_ohm: float
    quadrant: int
    gain: str = "poles"
    plane: str = "xy"
    extent_m: float = DEFAULT_EXTENT_M
    resolution: int = DEFAULT_RESOLUTION
    base: dict[str, Any] = field(default_factory=dict)
    """Other scenario keys of every cell (dotted), e.g. ``poles_per_s``, ``duration_s``."""

    def __post_init__(self) -> None:
        from edt_tether.model.errors import ParameterError

        if self.plane not in PLANES:
            raise ParameterError(f"plane = {self.plane!r} must be one of {', '.join(PLANES)}")
        if not (math.isfinite(self.extent_m) and self.extent_m > 0.0):
            raise ParameterError(f"extent = {self.extent_m!r} must be a number > 0 m")
        if isinstance(self.resolution, bool) or not isinstance(self.resolution, int) \
                or not 2 <= self.resolution <= 201:
            raise ParameterError(f"resolution = {self.resolution!r} must be an integer in [2, 201]")

    def base_scenario(self) -> dict[str, Any]:
        values = {"controller": "linear", "from_res_u_ohm": float(self.res_u_ohm),
                  "to_res_u_ohm": float(self.res_u_ohm), "quadrant": int(self.quadrant),
                  "linear_gain": self.gain}
        values.update(self.base)
        return values

    def axes(self, omega_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The values of the two grid axes (m, and m or m/s)."""
        _, _, rate = PLANES[self.plane]
        first = np.linspace(-self.extent_m, self.extent_m, self.resolution)
        return first, first * omega_rad_s if rate else first.copy()

    def spec_document(self) -> dict[str, Any]:
        """The campaign SPEC of the map (what ``edt campaign`` would run)."""
        keys, _, _ = PLANES[self.plane]
        omega = Scenario.from_dict(self.base_scenario()).tether.orbital_rate_rad_s
        first, second = self.axes(omega)
        return {"base": self.base_scenario(),
                "grid": {keys[0]: [float(v) for v in first], keys[1]: [float(v) for v in second]}}


@dataclass
class AttractionMap:
    """A computed map: one row per cell (the grid's order, axis 2 fastest)."""

    request: MapRequest
    omega_rad_s: float
    first: np.ndarray
    """Axis-1 value of each cell."""
    second: np.ndarray
    settled: np.ndarray
    kinds: list[str]
    sentences: list[str | None]
    scenarios: list[str]
    """Each cell's scenario as JSON (``edt simulate --scenario FILE`` runs it)."""

    @property
    def columns(self) -> tuple[str, str]:
        return PLANES[self.request.plane][1]

    def distances_m(self) -> np.ndarray:
        """Each cell's distance from the equilibrium, |d1| and |d2| (d2 / w on a rate axis) combined
        in the Euclidean norm (m)."""
        rate = PLANES[self.request.plane][2]
        second = self.second / self.omega_rad_s if rate else self.second
        return np.hypot(self.first, second)

    @property
    def settled_fraction(self) -> float:
        return float(np.mean(self.settled)) if len(self.settled) else math.nan

    def largest_settled_radius_m(self) -> float:
        """See the module docstring."""
        return largest_settled_radius_m(self.distances_m(), self.settled)

    def summary(self) -> dict[str, Any]:
        """The JSON of ``edt attraction --json`` (docs/cli.md)."""
        return {"res_u_ohm": float(self.request.res_u_ohm), "quadrant": int(self.request.quadrant),
                "gain": self.request.gain, "plane": self.request.plane, "cells": int(len(self.settled)),
                "settled_fraction": self.settled_fraction,
                "largest_settled_radius_m": self.largest_settled_radius_m(),
                "extent_m": float(self.request.extent_m), "resolution": int(self.request.resolution),
                "kinds": {kind: int(sum(k == kind for k in self.kinds)) for kind in domain.KINDS}}


def largest_settled_radius_m(distances_m: np.ndarray, settled: np.ndarray) -> float:
    """The largest distance of a settled cell with no unsettled cell nearer (m), 0 if none."""
    order = np.argsort(distances_m, kind="stable")
    radius = 0.0
    for index in order:
        if not settled[index]:
            break
        radius = float(distances_m[index])
    return radius


def run_cells(documents: Sequence[dict[str, Any]], client: Any = None) -> list[dict[str, list[Any]]]:
    """The campaign columns of every SPEC: in this process (``client`` None) or on Dask.

    Both run :func:`edt_tether.campaign.engine.run_chunk`, the task of every campaign worker.
    """
    from edt_tether.campaign.engine import run_chunk
    from edt_tether.campaign.spec import parse_spec

    specs = [parse_spec(document, check_cases=False) for document in documents]
    if client is None:
        return [run_chunk(spec.to_dict(), 0, spec.cases) for spec in specs]
    futures = [[client.submit(run_chunk, spec.to_dict(), start, min(start + spec.chunk_size, spec.cases),
                              pure=False) for start in range(0, spec.cases, spec.chunk_size)]
               for spec in specs]
    results = []
    for chunks in futures:
        columns: dict[str, list[Any]] = {}
        for future in chunks:
            for key, values in future.result().items():
                columns.setdefault(key, []).extend(values)
        results.append(columns)
    return results


def from_columns(request: MapRequest, columns: dict[str, list[Any]]) -> AttractionMap:
    """The map of a request from its campaign columns."""
    keys = ("ok", "failure", "infeasible_command_count", "res_u_commanded_min_ohm", "final_error_m")
    verdicts = [domain.verdict({key: columns[key][i] for key in keys}) for i in range(len(columns["case"]))]
    omega = Scenario.from_dict(request.base_scenario()).tether.orbital_rate_rad_s
    axes, _, _ = PLANES[request.plane]
    return AttractionMap(request, omega, np.asarray(columns[axes[0]], dtype=float),
                         np.asarray(columns[axes[1]], dtype=float), np.array([v.settled for v in verdicts]),
                         [v.kind for v in verdicts], [v.sentence for v in verdicts],
                         list(columns["scenario"]))


def compute_maps(requests: Sequence[MapRequest], client: Any = None) -> list[AttractionMap]:
    """Every map of ``requests`` (one campaign each, in one batch)."""
    columns = run_cells([request.spec_document() for request in requests], client)
    return [from_columns(request, cols) for request, cols in zip(requests, columns, strict=True)]


def write_cells(attraction: AttractionMap, path: Path) -> Path:
    """The cells as Parquet: the plane's two columns, ``settled``, ``kind``, ``failure``, ``scenario``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    first, second = attraction.columns
    table = pa.table({first: pa.array(attraction.first, pa.float64()),
                      second: pa.array(attraction.second, pa.float64()),
                      "settled": pa.array(attraction.settled, pa.bool_()),
                      "kind": pa.array(attraction.kinds, pa.string()),
                      "failure": pa.array(attraction.sentences, pa.string()),
                      "scenario": pa.array(attraction.scenarios, pa.string())})
    pq.write_table(table, path)
    return path


def write_outputs(attraction: AttractionMap, out: Path) -> dict[str, Any]:
    """PNG, Parquet and JSON of a map in ``out``; returns the JSON."""
    from edt_tether.analysis.design_figures import attraction_map

    out.mkdir(parents=True, exist_ok=True)
    summary = attraction.summary()
    attraction_map(attraction, out / PNG_NAME)
    write_cells(attraction, out / CELLS_NAME)
    (out / JSON_NAME).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary
