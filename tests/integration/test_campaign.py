"""`edt campaign`: SPEC checks, results equal to `edt simulate`, determinism, resumption,
Dask local cluster and an existing scheduler, dispersed values that reach their cases."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from edt_tether.campaign import command
from edt_tether.campaign.engine import NONDETERMINISTIC_COLUMNS, SUMMARY_KEYS
from edt_tether.campaign.spec import parse_spec
from edt_tether.model.equilibria import equilibrium_in_quadrant
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate

EDT = str(Path(sys.executable).with_name("edt"))
DASK = str(Path(sys.executable).with_name("dask"))

#: 2 x 3 grid points x 4 samples = 24 short cases (2,000 s) of the linear law and FL.
SPEC = {
    "base": {"controller": "fl", "from_res_u_ohm": 10.0, "to_res_u_ohm": 30.0, "maneuver_time_s": 1500.0,
             "duration_s": 2000.0, "actuator": "potentiometer"},
    "grid": {"controller": ["fl", "hybrid"], "initial_offset_m.0": [-50.0, 0.0, 50.0]},
    "samples": {"count": 4, "seed": 9,
                "vary": {"tether.subsatellite_mass_kg": {"normal": [30.0, 2.0]},
                         "potentiometer.rate_limit_ohm_s": {"uniform": [0.01, 5.0]},
                         "initial_offset_m.1": {"uniform": [-80.0, 80.0]}}},
    "chunk_size": 5,
}


def _write(tmp_path: Path, spec: dict, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(spec), encoding="utf-8")  # YAML 1.2 is a superset of JSON
    return path


def _campaign(*args: str, timeout: float = 240.0) -> subprocess.CompletedProcess:
    return subprocess.run([EDT, "campaign", *args], capture_output=True, text=True, timeout=timeout,
                          check=False)


def _rows(out: Path) -> list[dict]:
    table = pq.read_table(out / "results.parquet").to_pylist()
    return [{k: v for k, v in row.items() if k not in NONDETERMINISTIC_COLUMNS} for row in table]


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """SPEC on a local cluster of 2 workers, chunks of 5."""
    tmp = tmp_path_factory.mktemp("campaign")
    out = tmp / "out"
    done = _campaign(str(_write(tmp, SPEC)), "--out", str(out), "--workers", "2", "--json")
    assert done.returncode == 0, done.stderr
    return out


def test_results_have_one_row_per_case_with_the_documented_columns(local_run: Path) -> None:
    table = pq.read_table(local_run / "results.parquet")
    names = table.column_names
    assert names[:5] == ["case", "controller", "initial_offset_m.0", "tether.subsatellite_mass_kg",
                         "potentiometer.rate_limit_ohm_s"]
    # the summary's "controller" is the varied column of that name
    assert names[6] == "scenario" and names[7:] == [k for k in SUMMARY_KEYS if k != "controller"]
    assert table.column("case").to_pylist() == list(range(24))
    summary = json.loads((local_run / "summary.json").read_text(encoding="utf-8"))
    assert summary["cases"] == 24 and summary["workers"] == 2
    assert summary["ok"] + summary["failed"] == 24
    assert summary["converged"] == sum(table.column("converged").to_pylist())
    assert summary["trajectories_per_s"] == pytest.approx(24 / summary["wall_time_s"])
    assert (local_run / "grid.png").stat().st_size > 5000
    assert (local_run / "histograms.png").stat().st_size > 5000


def test_every_row_equals_edt_simulate_of_its_scenario(local_run: Path, tmp_path: Path) -> None:
    rows = pq.read_table(local_run / "results.parquet").to_pylist()
    for row in rows:
        offline = simulate(Scenario.from_dict(json.loads(row["scenario"]))).summary()
        for key in ("ok", "converged", "failure", "steps", "controller", "infeasible_command_count"):
            assert row[key] == offline[key], (key, row["case"])
        assert row["final_state"] == pytest.approx(offline["final_state"], abs=1e-6)
        assert row["res_total_min_ohm"] == pytest.approx(offline["res_total_min_ohm"], rel=1e-6)
    # and through the command line, for two rows: the scenario column is a valid --scenario FILE
    for row in rows[::17]:
        path = tmp_path / f"case{row['case']}.json"
        path.write_text(row["scenario"], encoding="utf-8")
        done = subprocess.run([EDT, "simulate", "--scenario", str(path), "--json"], capture_output=True,
                              text=True, timeout=120, check=False)
        assert done.returncode in (0, 1), done.stderr
        assert json.loads(done.stdout)["final_state"] == pytest.approx(row["final_state"], abs=1e-6)


def test_every_dispersed_value_reaches_its_case(local_run: Path) -> None:
    """Drawn, recorded and applied: the row's column, its scenario and its outcome agree, and
    the same case with the base value comes out differently."""
    spec = parse_spec(SPEC)
    rows = pq.read_table(local_run / "results.parquet").to_pylist()
    for row in rows[:8]:
        drawn = spec.values(row["case"])
        scenario = json.loads(row["scenario"])
        mass = drawn["tether.subsatellite_mass_kg"]
        assert row["tether.subsatellite_mass_kg"] == mass == scenario["tether"]["subsatellite_mass_kg"]
        assert row["potentiometer.rate_limit_ohm_s"] == scenario["potentiometer"]["rate_limit_ohm_s"]
        assert row["initial_offset_m.0"] == scenario["initial_offset_m"][0]
        assert row["initial_offset_m.1"] == scenario["initial_offset_m"][1]
        # the mass moved the target equilibrium: the target is that mass's
        target = equilibrium_in_quadrant(30.0, 3, TetherParameters(subsatellite_mass_kg=mass))
        assert row["target_x_m"] == pytest.approx(target.x_m, abs=1e-9)
        assert abs(row["target_x_m"] - equilibrium_in_quadrant(30.0, 3).x_m) > 1.0
        # the rate limit and the offset changed the trajectory
        for key, base_value in (("potentiometer.rate_limit_ohm_s", 10.0), ("initial_offset_m.1", 0.0)):
            changed = dict(scenario)
            if key.startswith("potentiometer"):
                changed["potentiometer"] = dict(scenario["potentiometer"], rate_limit_ohm_s=base_value)
            else:
                changed["initial_offset_m"] = [scenario["initial_offset_m"][0], base_value]
            other = simulate(Scenario.from_dict(changed)).summary()["final_state"]
            assert other is None or row["final_state"] is None or other != row["final_state"], key


def test_results_do_not_depend_on_workers_chunks_or_order_and_a_lost_chunk_is_redone(
        local_run: Path, tmp_path: Path) -> None:
    spec_path = _write(tmp_path, dict(SPEC, chunk_size=7))
    out = tmp_path / "one_worker"
    first = _campaign(str(spec_path), "--out", str(out), "--workers", "1", "--no-plots")
    assert first.returncode == 0, first.stderr
    assert _rows(out) == _rows(local_run)
    chunks = sorted((out / "chunks").glob("*.parquet"))
    # 24 cases in chunks of at most 7 on one worker, the tail guided: ceil(remaining / 2)
    assert [path.stem for path in chunks] == [f"cases-{a:09d}-{b:09d}" for a, b in
                                              ((0, 7), (7, 14), (14, 19), (19, 22), (22, 23), (23, 24))]
    chunks[1].unlink()
    again = _campaign(str(spec_path), "--out", str(out), "--workers", "1", "--no-plots", "--json")
    assert again.returncode == 0, again.stderr
    summary = json.loads(again.stdout)
    assert (summary["cases_run"], summary["cases_resumed"]) == (7, 17)
    assert _rows(out) == _rows(local_run)


def _on_a_terminal(argv: list[str], timeout: float = 240.0) -> tuple[int, str]:
    """(exit status, what it wrote to the terminal) of ``edt ARGV`` with stderr on a pty."""
    import pty

    primary, secondary = pty.openpty()
    try:
        process = subprocess.Popen([EDT, *argv], stdout=subprocess.DEVNULL, stderr=secondary)
        os.close(secondary)
        output = b""
        while True:
            try:
                chunk = os.read(primary, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            output += chunk
        process.wait(timeout=timeout)
    finally:
        os.close(primary)
    return process.returncode, output.decode(errors="replace")


def test_a_killed_campaign_keeps_its_finished_chunks_and_progress_shows_on_a_terminal(
        tmp_path: Path) -> None:
    spec = dict(SPEC, base=dict(SPEC["base"], duration_s=20000.0), samples=dict(SPEC["samples"], count=100),
                chunk_size=4)  # 600 cases, 150 chunks
    spec_path = _write(tmp_path, spec)
    out = tmp_path / "killed"
    process = subprocess.Popen([EDT, "campaign", str(spec_path), "--out", str(out), "--workers", "1",
                                "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + 180.0
        while len(list((out / "chunks").glob("*.parquet"))) < 3:
            assert process.poll() is None and time.monotonic() < deadline, process.communicate()
            time.sleep(0.02)
        os.killpg(process.pid, signal.SIGKILL)
        _, log = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert "cases/s" not in log and "ETA" not in log  # stderr was no terminal: no progress line
    kept = len(list((out / "chunks").glob("*.parquet")))
    assert 3 <= kept < 150 and not (out / "results.parquet").exists()
    code, terminal = _on_a_terminal(["campaign", str(spec_path), "--out", str(out), "--workers", "1",
                                     "--no-plots"])
    assert code == 0, terminal
    assert "600/600 cases" in terminal and "cases/s" in terminal and "ETA" in terminal
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert (summary["cases"], summary["cases_resumed"]) == (600, 4 * kept)


def test_a_changed_spec_is_refused_for_the_same_directory(local_run: Path, tmp_path: Path) -> None:
    changed = dict(SPEC, grid=dict(SPEC["grid"], controller=["fl"]))
    done = _campaign(str(_write(tmp_path, changed)), "--out", str(local_run), "--no-plots")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"edt campaign: error: argument --out: {local_run} holds the results of another SPEC "
        "(grid.controller changed since its first run); choose another DIR or remove it"]


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_an_existing_cluster_gives_the_same_results(local_run: Path, tmp_path: Path) -> None:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ)
    processes = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                   "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  env=env, start_new_session=True)]
    try:
        processes.append(subprocess.Popen([DASK, "worker", address, "--nworkers", "2", "--nthreads", "1",
                                           "--no-dashboard", "--local-directory", str(tmp_path / "dask")],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                                          start_new_session=True))
        from distributed import Client

        with Client(address, timeout="30s") as client:  # both workers registered before the run
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "cluster"
        done = _campaign(str(_write(tmp_path, SPEC)), "--out", str(out), "--scheduler", address, "--json",
                         "--no-plots")
        assert done.returncode == 0, done.stderr
        summary = json.loads(done.stdout)
        assert (summary["scheduler"], summary["workers"]) == (address, 2)
        assert _rows(out) == _rows(local_run)
    finally:
        for process in processes:
            os.killpg(process.pid, signal.SIGTERM)
        for process in processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(timeout=10)


BAD_SPECS = [
    ({"colour": 1}, "unknown SPEC key 'colour'"),
    ({"base": {"tether": {"mass": 30}}}, "base.tether.mass: unknown scenario key"),
    ({"base": {"duration_s": {"": 0}}}, "base.duration_s.: a key and each of its dotted parts must not"),
    ({"base": {"quadrant": 3.0}}, "base.quadrant = 3.0 must be one of 3, 4"),
    ({"base": {"duration_s": "1.0e9"}}, "base.duration_s = '1.0e9' must be a number"),
    ({"grid": {"quadrant": []}}, "grid.quadrant is an empty list"),
    ({"grid": {"quadrant": [3, 5]}}, "grid.quadrant = 5 must be one of 3, 4"),
    ({"grid": {"initial_offset_m.2": [1.0]}}, "initial_offset_m has 2 elements"),
    ({"grid": {"k1_per_s": 0.01}}, "grid.k1_per_s must be a list of values"),
    ({"samples": {"count": 0, "vary": {"k1_per_s": {"uniform": [0.01, 0.02]}}}},
     "samples.count = 0 must be an integer"),
    ({"samples": {"count": 3, "vary": {"k1_per_s": {"beta": [1, 2]}}}},
     "samples.vary.k1_per_s must be one of"),
    ({"samples": {"count": 3, "vary": {"k1_per_s": {"uniform": [0.02, 0.01]}}}},
     "samples.vary.k1_per_s.uniform = [0.02, 0.01]: lo must be below hi"),
    ({"samples": {"count": 3, "vary": {"k1_per_s": {"normal": [0.01, 0.0]}}}},
     "the standard deviation must be > 0"),
    ({"samples": {"count": 3, "vary": {"quadrant": {"uniform": [3, 4]}}}},
     "samples.vary.quadrant: uniform draws numbers, but quadrant is one of 3, 4; use choice"),
    ({"samples": {"count": 3, "vary": {"actuator": {"choice": ["ideal", "servo"]}}}},
     "samples.vary.actuator.choice = 'servo' must be one of 'ideal', 'potentiometer'"),
    ({"samples": {"count": 200, "seed": 1, "vary": {"tether.subsatellite_mass_kg": {"normal": [1.0, 2.0]}}}},
     "samples.vary.tether.subsatellite_mass_kg: case "),
    ({"grid": {"control_period_s": [10.0, 100000.0]}, "base": {"duration_s": 1000.0}},
     "grid.control_period_s: case 1 (control_period_s = 100000): duration_s = 1000.0 must be >= "
     "control_period_s"),
]


@pytest.mark.parametrize(("spec", "message"), BAD_SPECS)
def test_bad_spec_exits_2_with_one_line_naming_the_key(tmp_path: Path, capsys, spec: dict,
                                                       message: str) -> None:
    out = tmp_path / "out"
    code = command.main([str(_write(tmp_path, spec)), "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"edt campaign: error: SPEC {tmp_path / 'spec.yaml'}: ")
    assert message in lines[0], lines[0]
    assert not out.exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["--workers", "0"], "argument --workers: must be an integer in [1, 1024], got 0"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
     "argument --workers: not allowed with --scheduler"),
])
def test_bad_arguments_exit_2(tmp_path: Path, capsys, argv: list[str], message: str) -> None:
    with pytest.raises(SystemExit) as exit_:
        command.main([str(_write(tmp_path, SPEC)), "--out", str(tmp_path / "out"), *argv])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err


def test_an_unreachable_scheduler_exits_2_naming_it(tmp_path: Path, capsys) -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    code = command.main([str(_write(tmp_path, SPEC)), "--out", str(tmp_path / "out"), "--scheduler", address])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(f"edt campaign: error: argument --scheduler: cannot reach {address}")
