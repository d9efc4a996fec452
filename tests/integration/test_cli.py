"""The `edt` command line: JSON contract, CSV output and one-line errors with exit status 2."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import run_edt
from maneuver_cases import RES_I_OHM

#: The console script installed next to the interpreter running the tests (the venv's).
EDT = str(Path(sys.executable).with_name("edt"))

R0 = 7671.0e3
OMEGA = math.sqrt(3.986004418e14 / R0**3)
B0 = math.sqrt(29619.4**2 + 1728.2**2 + 5186.1**2) * 1e-9 * (6371.2e3 / R0) ** 3
L, EA = 5000.0, 70e9 * math.pi * 1e-6

EQUILIBRIUM_KEYS = {"quadrant", "x_m", "y_m", "tension_n", "current_a", "alpha_rad", "eigenvalues",
                    "unstable", "controllable"}
SIMULATE_KEYS = {"ok", "converged", "failure", "final_error_m", "y_peak_to_peak_after_maneuver_m",
                 "res_total_min_ohm", "res_total_max_ohm", "res_u_commanded_min_ohm",
                 "infeasible_command_count", "wall_time_s"}
CSV_COLUMNS = ["time_s", "x_m", "x_dot_m_s", "y_m", "y_dot_m_s", "x_ref_m", "res_u_commanded_ohm",
               "res_u_applied_ohm", "mode"]


def _edt(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([EDT, *args], capture_output=True, text=True, timeout=timeout, check=False)


@pytest.fixture(scope="module")
def equilibria_10() -> dict:
    done = _edt("equilibria", "--res-u", "10", "--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_equilibria_json_contract(equilibria_10: dict) -> None:
    payload = equilibria_10
    assert {"res_i_ohm", "b0_tesla", "equilibria"} <= set(payload)
    assert payload["res_i_ohm"] == pytest.approx(RES_I_OHM, rel=1e-12)
    assert payload["res_i_ohm"] == pytest.approx(43.6, abs=0.05)
    assert payload["b0_tesla"] == pytest.approx(B0, rel=1e-12)
    found = payload["equilibria"]
    assert [e["quadrant"] for e in found] == [3, 4]
    for e in found:
        assert set(e) >= EQUILIBRIUM_KEYS
        assert isinstance(e["quadrant"], int) and isinstance(e["unstable"], bool)
        assert isinstance(e["controllable"], bool)
        assert (e["x_m"] > 0.0) == (e["quadrant"] == 4) and e["y_m"] < 0.0
        assert len(e["eigenvalues"]) == 4 and all(len(pair) == 2 for pair in e["eigenvalues"])
        assert sum(re > 0.0 for re, _ in e["eigenvalues"]) == 2
        # complex eigenvalues of a real matrix come in conjugate pairs
        values = np.sort_complex([complex(re, im) for re, im in e["eigenvalues"]])
        np.testing.assert_allclose(np.sort_complex(values.conj()), values, rtol=0.0, atol=1e-12)
        assert e["unstable"] is True and e["controllable"] is True
        # Eq. (14) with Res = Res_u + Res_i, and the arc relations (Eqs. 7, 11, 20, 21)
        x, y = e["x_m"], e["y_m"]
        current = B0 / (10.0 + RES_I_OHM) * (OMEGA * R0 * x + 0.5 * OMEGA * (x * x + y * y))
        assert e["current_a"] == pytest.approx(current, rel=1e-9)
        radius = (1.0 + e["tension_n"] / EA) * L / (2.0 * e["alpha_rad"])
        assert 2.0 * radius * math.sin(e["alpha_rad"]) == pytest.approx(math.hypot(x, y), rel=1e-9)
        assert e["tension_n"] == pytest.approx(radius * B0 * abs(e["current_a"]), rel=1e-9)
    q4 = found[1]
    assert q4["x_m"] == pytest.approx(1153.0, abs=5.0) and q4["y_m"] == pytest.approx(-3597.0, abs=5.0)


def test_equilibria_json_res_u_50_paper_numbers() -> None:
    done = _edt("equilibria", "--res-u", "50", "--json")
    assert done.returncode == 0 and done.stderr == ""
    q4 = [e for e in json.loads(done.stdout)["equilibria"] if e["quadrant"] == 4]
    assert len(q4) == 1
    assert q4[0]["x_m"] == pytest.approx(3434.0, abs=5.0) and q4[0]["y_m"] == pytest.approx(-3026.0, abs=5.0)


def test_equilibria_human_output(equilibria_10: dict) -> None:
    done = _edt("equilibria", "--res-u", "10")
    assert done.returncode == 0
    lines = done.stdout.splitlines()
    assert "Res_i = 43.61 ohm" in lines[0]
    assert sum("unstable, controllable" in line for line in lines) == 2


def test_simulate_json_and_csv(tmp_path: Path, equilibria_10: dict) -> None:
    table = tmp_path / "run.csv"
    done = _edt("simulate", "--controller", "fl", "--from-res-u", "10", "--to-res-u", "50", "--quadrant", "3",
                "--maneuver-time", "30000", "--duration", "2000", "--json", "--csv", str(table))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert set(summary) >= SIMULATE_KEYS
    assert summary["ok"] is True and summary["failure"] is None
    # the run ended long before the maneuver did: not converged, no settle-window amplitude
    assert summary["converged"] is False
    assert summary["y_peak_to_peak_after_maneuver_m"] is None
    assert isinstance(summary["infeasible_command_count"], int) and summary["infeasible_command_count"] == 0
    assert isinstance(summary["wall_time_s"], float) and summary["wall_time_s"] >= 0.0
    with table.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == CSV_COLUMNS
    data = rows[1:]
    assert len(data) == 201  # t = 0, 10, ..., 2000 s
    times = [float(r[0]) for r in data]
    assert times == pytest.approx([10.0 * k for k in range(201)])
    assert {r[8] for r in data} == {"FEEDBACK_LINEARIZATION"}
    numbers = np.array([[float(v) for v in r[1:8]] for r in data])
    # starts at rest at the quadrant-3 equilibrium that `edt equilibria --res-u 10` reports
    q3 = equilibria_10["equilibria"][0]
    assert numbers[0, 0] == q3["x_m"] and numbers[0, 2] == q3["y_m"]
    assert numbers[0, 1] == 0.0 and numbers[0, 3] == 0.0
    assert numbers[0, 5] == pytest.approx(10.0, abs=1e-6)  # the start's own Res_u
    np.testing.assert_array_equal(numbers[:, 6], numbers[:, 5])  # ideal actuator
    # the summary is made of the same samples
    assert summary["res_total_min_ohm"] == pytest.approx(numbers[:, 6].min() + RES_I_OHM, rel=1e-12)
    assert summary["res_total_max_ohm"] == pytest.approx(numbers[:, 6].max() + RES_I_OHM, rel=1e-12)
    assert summary["res_u_commanded_min_ohm"] == pytest.approx(numbers[:, 5].min(), rel=1e-12)
    target = (summary["target_x_m"], summary["target_y_m"])
    final = numbers[-1]
    assert summary["final_error_m"] == pytest.approx(math.hypot(final[0] - target[0], final[2] - target[1]),
                                                     rel=1e-12)
    # x follows the reference x_Ad(t) = x0 + (x1 - x0)(10 tau^3 - 15 tau^4 + 6 tau^5)
    tau = np.asarray(times) / 30000.0
    x_ref = q3["x_m"] + (target[0] - q3["x_m"]) * tau**3 * (10 - 15 * tau + 6 * tau**2)
    np.testing.assert_allclose(numbers[:, 4], x_ref, rtol=0.0, atol=1e-6)


def test_simulate_fig8_converges() -> None:
    done = _edt("simulate", "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["ok"] is True and summary["converged"] is True
    assert summary["res_total_min_ohm"] > RES_I_OHM and summary["res_u_commanded_min_ohm"] > 0.0
    assert abs(summary["final_state"][0] - summary["target_x_m"]) <= 1.0
    assert summary["y_peak_to_peak_after_maneuver_m"] > 0.0


def test_simulate_failed_run_exits_1_with_a_failure_sentence() -> None:
    done = _edt("simulate", "--to-quadrant", "4", "--json")
    assert done.returncode == 1
    summary = json.loads(done.stdout)
    assert summary["ok"] is False and summary["converged"] is False
    assert "ZeroCurrentError" in summary["failure"]


@pytest.mark.parametrize(("args", "flag"), [
    (["equilibria", "--res-u", "10", "--mass", "-30"], "--mass"),
    (["simulate", "--controller", "pid"], "--controller"),
    (["simulate", "--mass", "20000", "--duration", "100"], "--mass"),
])
def test_bad_arguments_exit_2_with_one_line_subprocess(args: list[str], flag: str) -> None:
    done = _edt(*args)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert flag in lines[0] and "error" in lines[0]


@pytest.mark.parametrize(("args", "flag", "words"), [
    (["equilibria", "--res-u", "-1"], "--res-u", "must be a number in [0, 100000] ohm, got -1"),
    (["equilibria", "--res-u", "nan"], "--res-u", "got nan"),
    (["equilibria", "--res-u", "inf"], "--res-u", "got inf"),
    (["equilibria", "--res-u", "ten"], "--res-u", "must be a number"),
    (["equilibria"], "--res-u", "required"),
    (["equilibria", "--res-u", "10", "--mass", "0"], "--mass", "(0, 100000] kg, got 0"),
    (["equilibria", "--res-u", "10", "--mass", "nan"], "--mass", "got nan"),
    (["equilibria", "--res-u", "10", "--mass", "2e5"], "--mass", "(0, 100000] kg"),
    (["simulate", "--mass", "-1"], "--mass", "(0, 100000] kg, got -1"),
    (["simulate", "--controller", "pid"], "--controller",
     "one of 'linear', 'fl', 'hybrid', 'scheduled', got pid"),
    (["simulate", "--actuator", "servo"], "--actuator", "one of 'ideal', 'potentiometer'"),
    (["simulate", "--quadrant", "5"], "--quadrant", "one of 3, 4, got 5"),
    (["simulate", "--quadrant", "3.0"], "--quadrant", "one of 3, 4, got 3.0"),
    (["simulate", "--from-res-u", "nan"], "--from-res-u", "got nan"),
    (["simulate", "--to-res-u", "-5"], "--to-res-u", "[0, 100000] ohm"),
    (["simulate", "--to-res-u", "2e5"], "--to-res-u", "[0, 100000] ohm"),
    (["simulate", "--maneuver-time", "0"], "--maneuver-time", "[0.001, 1e+09] s"),
    (["simulate", "--duration", "5"], "--duration", "control_period"),
    (["simulate", "--duration", "1e12"], "--duration", "[0.001, 1e+09] s, got 1e12"),
    (["simulate", "--duration", "1e9"], "--duration", "at most 1000000"),
    (["simulate", "--initial-offset", "nan", "0"], "--initial-offset", "got nan"),
    (["simulate", "--poles", "-1e-3", "-2e-3", "-3e-3", "1e-3"], "--poles", "[-10, 0) 1/s, got 1e-3"),
    (["simulate", "--poles", "-1e6", "-2e-3", "-3e-3", "-1e-3"], "--poles", "[-10, 0) 1/s, got -1e6"),
    (["simulate", "--poles", "-1e-3", "-1e-3", "-2e-3", "-3e-3", "--controller", "linear"], "--poles",
     "distinct"),
    (["simulate", "--k1", "0"], "--k1", "(0, 1000] 1/s, got 0"),
    (["simulate", "--k1", "1e9"], "--k1", "(0, 1000] 1/s, got 1e9"),
    (["simulate", "--mass", "20000"], "--mass", "from_res_u_ohm = 10 ohm has no relative equilibrium"),
    (["simulate", "--scenario", "/nonexistent/s.yaml"], "scenario file /nonexistent/s.yaml",
     "No such file"),
    (["simulate", "--csv", "/nonexistent/dir/out.csv"], "--csv", "cannot write"),
    (["teleport"], "teleport", "invalid choice"),
])
def test_bad_arguments_exit_2_naming_the_argument(args: list[str], flag: str, words: str, capsys) -> None:
    code, out, err = run_edt(args, capsys)
    assert code == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert flag in lines[0] and words in lines[0], lines[0]


def test_target_without_equilibrium_names_the_target_flag(monkeypatch, capsys) -> None:
    """The start has an equilibrium, the target does not: the error names --to-res-u."""
    import edt_tether.scenario as scenario_module
    from edt_tether.model.errors import ParameterError

    real = scenario_module.equilibrium_in_quadrant

    def only_the_start(res_u_ohm: float, quadrant: int, params=None):
        if res_u_ohm == 77.0:
            raise ParameterError(f"no relative equilibrium in quadrant {quadrant} for {res_u_ohm:g} ohm")
        return real(res_u_ohm, quadrant, params)

    monkeypatch.setattr(scenario_module, "equilibrium_in_quadrant", only_the_start)
    code, out, err = run_edt(["simulate", "--to-res-u", "77", "--json"], capsys)
    assert code == 2 and out == ""
    assert err.splitlines() == [
        "edt simulate: error: argument --to-res-u: "
        "to_res_u_ohm = 77 ohm has no relative equilibrium in quadrant 3"]


def test_poles_in_scientific_notation_are_numbers_not_options(capsys) -> None:
    """The paper's poles typed as printed: the same run as the default poles."""
    base = ["simulate", "--controller", "linear", "--from-res-u", "50", "--to-res-u", "50",
            "--initial-offset", "5", "-3", "--duration", "500", "--json"]
    code, out, err = run_edt(base + ["--poles", "-2.5e-3", "-2e-3", "-1.5e-3", "-1e-3"], capsys)
    assert code == 0, err
    explicit = json.loads(out)
    code, out, err = run_edt(base, capsys)
    assert code == 0, err
    default = json.loads(out)
    assert explicit["final_state"] == default["final_state"]
    code, out, err = run_edt(base + ["--poles", "-5e-3", "-4e-3", "-3e-3", "-2e-3"], capsys)
    assert code == 0, err
    assert json.loads(out)["final_state"] != default["final_state"]
