"""edt attraction: a map's cells are edt simulate runs, its files and JSON, its radius."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from edt_tether.analysis import attraction
from edt_tether.control import domain
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate

from edt_tether import cli


@pytest.fixture(scope="module")
def xy_map(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("map")
    code = cli.main(
        [
            "attraction",
            "--res-u",
            "120",
            "--quadrant",
            "4",
            "--extent",
            "200",
            "--resolution",
            "5",
            "--linear-gain",
            "designed",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert code == 0
    return out, json.loads((out / attraction.JSON_NAME).read_text(encoding="utf-8"))


def test_files_and_json_keys(xy_map) -> None:
    out, summary = xy_map
    assert (out / "attraction.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = pq.read_table(out / "cells.parquet")
    assert table.column_names == ["dx_m", "dy_m", "settled", "kind", "failure", "scenario"]
    assert table.num_rows == 25 == summary["cells"]
    assert (summary["res_u_ohm"], summary["quadrant"], summary["gain"], summary["plane"]) == (
        120.0,
        4,
        "designed",
        "xy",
    )
    settled = table.column("settled").to_pylist()
    assert summary["settled_fraction"] == pytest.approx(sum(settled) / 25)
    assert sorted(set(table.column("dx_m").to_pylist())) == [-200.0, -100.0, 0.0, 100.0, 200.0]
    assert sum(summary["kinds"].values()) == 25 and summary["kinds"]["settled"] == sum(settled)
    failures = table.column("failure").to_pylist()
    assert all((f is None) == s for f, s in zip(failures, settled, strict=True))


def test_a_sample_of_cells_equals_edt_simulate(xy_map) -> None:
    out, _ = xy_map
    rows = pq.read_table(out / "cells.parquet").to_pylist()
    settled = [row for row in rows if row["settled"]]
    failed = [row for row in rows if not row["settled"]]
    assert settled and failed
    sample = settled[::4] + failed[:3]
    for row in sample:
        scenario = Scenario.from_dict(json.loads(row["scenario"]))
        assert scenario.initial_offset_m == (row["dx_m"], row["dy_m"])
        assert (
            scenario.controller,
            scenario.from_res_u_ohm,
            scenario.to_res_u_ohm,
            scenario.linear_gain,
        ) == ("linear", 120.0, 120.0, "designed")
        offline = domain.verdict(simulate(scenario).summary())
        assert (offline.settled, offline.kind, offline.sentence) == (
            row["settled"],
            row["kind"],
            row["failure"],
        )


def test_a_rate_plane_cell_starts_with_that_velocity(tmp_path: Path) -> None:
    request = attraction.MapRequest(10.0, 3, "poles", "y-ydot", 300.0, 3, {"duration_s": 20000.0})
    (result,) = attraction.compute_maps([request])
    omega = Scenario().tether.orbital_rate_rad_s
    assert result.columns == ("dy_m", "dy_dot_m_s")
    np.testing.assert_allclose(sorted(set(result.second)), [-300.0 * omega, 0.0, 300.0 * omega])
    corner = Scenario.from_dict(json.loads(result.scenarios[0]))
    assert corner.initial_offset_m == (0.0, -300.0)
    assert corner.initial_velocity_m_s == pytest.approx((0.0, -300.0 * omega))
    offline = simulate(corner)
    assert offline.states[0][3] == pytest.approx(-300.0 * omega) and offline.states[0][1] == 0.0
    assert domain.verdict(offline.summary()).settled == bool(result.settled[0])
    attraction.write_cells(result, tmp_path / "cells.parquet")
    assert pq.read_table(tmp_path / "cells.parquet").column_names[:2] == ["dy_m", "dy_dot_m_s"]


def test_largest_settled_radius_stops_at_the_nearest_failure() -> None:
    distances = np.array([0.0, 10.0, 10.0, 20.0, 30.0])
    assert attraction.largest_settled_radius_m(distances, np.array([True, True, True, False, True])) == 10.0
    assert attraction.largest_settled_radius_m(distances, np.array([False, True, True, True, True])) == 0.0
    assert attraction.largest_settled_radius_m(distances, np.ones(5, bool)) == 30.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--res-u", "10", "--quadrant", "4", "--resolution", "1"],
            "argument --resolution: must be an integer in [2, 201], got 1",
        ),
        (["--res-u", "10", "--quadrant", "5"], "argument --quadrant: must be one of 3, 4, got 5"),
        (["--res-u", "10", "--quadrant", "4", "--extent", "-3"], "argument --extent: must be > 0 m, got -3"),
        (
            ["--res-u", "10", "--quadrant", "4", "--linear-gain", "lqr"],
            "argument --linear-gain: must be one of",
        ),
        (["--quadrant", "4"], "arguments --res-u and --quadrant are required"),
        (
            ["--res-u", "10", "--quadrant", "4", "--mass", "20000"],
            "--res-u: from_res_u_ohm = 10 ohm has no relative",
        ),
    ],
)
def test_bad_arguments_exit_2_with_one_line(tmp_path: Path, capsys, argv: list[str], message: str) -> None:
    try:
        code = cli.main(["attraction", *argv, "--out", str(tmp_path / "out")])
    except SystemExit as stop:  # argparse's own errors
        code = stop.code
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "out" / "cells.parquet").exists()
