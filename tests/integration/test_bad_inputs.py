"""Bad inputs at the offline entry points: exit status, one line naming the culprit, no
traceback, nothing written. (The ROS entry points have their own table in tests/system.)"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import run_edt
from edt_tether.settings import SCENARIO, nest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from edt_tether import cli

EDT = str(Path(sys.executable).with_name("edt"))


#: (scenario file text, the words of the one-line error)
BAD_FILES = [
    ("controller: [fl]\n", "controller = ['fl'] must be one of 'linear', 'fl', 'hybrid'"),
    ("duration_s: '1.0e9'\n", "duration_s = '1.0e9' must be a number in [0.001, 1e+09] s"),
    ("duration_s: 1.0e9\n", "duration_s = 1e+09 s is 100000000 control steps"),
    ("implicit_fl: 'yes'\n", "implicit_fl = 'yes' must be true or false"),
    ("quadrant: 3.0\n", "quadrant = 3.0 must be one of 3, 4"),
    ("tether: 30\n", "tether must be a mapping of tether.* keys, got 30"),
    ("tether:\n  subsatellite_mass_kg: {kg: 30}\n", "tether.subsatellite_mass_kg = {kg: ...}: a mapping"),
    ("tether:\n  subsatellite_mass: 30\n", "tether.subsatellite_mass: unknown scenario key"),
    ("poles_per_s: [-1e-3, -1e-3, -2e-3, -3e-3]\n", "must be distinct"),
    ("potentiometer: {min_ohm: 50, max_ohm: 20}\n", "potentiometer.max_ohm"),
    ("colour: red\n", "colour: unknown scenario key"),
    ("- 1\n- 2\n", "must be a mapping of scenario keys"),
    ("controller: fl\n  bad: indent\n", "not YAML or JSON (line 2)"),
    ("{\"controller\": \"fl\"", "not YAML or JSON"),
    ("to_res_u_ohm: 1.0e+5\n", "to_res_u_ohm = 100000 ohm has no relative equilibrium in quadrant 3"),
]


@pytest.mark.parametrize(("text", "words"), BAD_FILES)
def test_bad_scenario_file_exits_2_naming_file_and_key(tmp_path: Path, capsys, text: str, words: str) -> None:
    path = tmp_path / "run.yaml"
    path.write_text(text, encoding="utf-8")
    argv = ["simulate", "--scenario", str(path), "--csv", str(tmp_path / "out.csv")]
    code, out, err = run_edt(argv, capsys)
    assert code == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"edt simulate: error: scenario file {path}: "), lines[0]
    assert words in lines[0], lines[0]
    assert not (tmp_path / "out.csv").exists()


def test_unreadable_files(tmp_path: Path, capsys) -> None:
    binary = tmp_path / "latin1.yaml"
    binary.write_bytes("controller: f\xe9\n".encode("latin-1"))
    cases = [(tmp_path / "missing.yaml", "No such file or directory"), (tmp_path, "Is a directory"),
             (binary, "not UTF-8 text")]
    for path, words in cases:
        code, out, err = run_edt(["simulate", "--scenario", str(path)], capsys)
        assert (code, out) == (2, "")
        assert err.splitlines() == [f"edt simulate: error: scenario file {path}: {words}"]


def test_flags_override_the_file_and_name_themselves(tmp_path: Path, capsys) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("controller: linear\nfrom_res_u_ohm: 50\nto_res_u_ohm: 50\nduration_s: 200\n"
                    "k1_per_s: 0.5\n", encoding="utf-8")
    code, out, err = run_edt(["simulate", "--scenario", str(path), "--duration", "100", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["steps"] == 11  # the flag's 100 s, not the file's 200 s
    code, out, err = run_edt(["simulate", "--scenario", str(path), "--k1", "2e3"], capsys)
    assert (code, out) == (2, "")
    assert err.splitlines() == [
        "edt simulate: error: argument --k1: must be a number in (0, 1000] 1/s, got 2e3"]


@pytest.mark.parametrize(("flag", "target"), [("--csv", "dir"), ("--summary", "dir"), ("--csv", "missing")])
def test_output_paths_are_checked_before_therun_edt(tmp_path: Path, capsys, flag: str, target: str) -> None:
    path = tmp_path if target == "dir" else tmp_path / "no" / "such" / "out.csv"
    code, out, err = run_edt(["simulate", "--duration", "100", flag, str(path)], capsys)
    assert (code, out) == (2, "")
    reason = "it is a directory" if target == "dir" else f"no directory {path.parent}"
    assert err.splitlines() == [f"edt simulate: error: argument {flag}: cannot write {path}: {reason}"]


def test_a_write_failing_at_the_end_still_prints_the_summary(tmp_path: Path, capsys, monkeypatch) -> None:
    from edt_tether import simulation

    def full_disk(self, path):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(simulation.SimulationResult, "write_csv", full_disk)
    argv = ["simulate", "--duration", "100", "--json", "--csv", str(tmp_path / "x.csv")]
    code, out, err = run_edt(argv, capsys)
    assert code == 1
    assert json.loads(out)["steps"] == 11
    assert err.splitlines() == [f"edt simulate: error: argument --csv: could not write {tmp_path / 'x.csv'}: "
                                "No space left on device"]


def test_a_model_event_at_t0_is_a_failed_run_not_a_traceback() -> None:
    done = subprocess.run([EDT, "simulate", "--initial-offset", "-5000", "0", "--json"], capture_output=True,
                          text=True, timeout=60, check=False)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    summary = json.loads(done.stdout)
    assert summary["steps"] == 0 and summary["final_state"] is None
    assert summary["failure"].startswith("controller at t = 0 s: chord-to-arc ratio")


# --- fuzzed scenario files through `edt simulate --scenario` ---------------------------------

_JUNK = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                  st.text(max_size=8), st.lists(st.floats(-1e4, 1e4), max_size=5),
                  st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))


def _value(key: str) -> st.SearchStrategy:
    setting = SCENARIO[key]
    if setting.choices:
        good = st.sampled_from(setting.choices)
    elif setting.kind is bool:
        good = st.booleans()
    elif setting.kind is list:
        good = st.lists(st.floats(setting.low, setting.high if setting.high < 0 or not setting.high_open else
                                  setting.high - 1e-9), min_size=setting.length, max_size=setting.length)
    else:
        good = st.floats(setting.low, setting.high)
    return st.one_of(good, _JUNK)


#: Keys fuzzed (duration and period are drawn short so that valid files run in a few steps).
_FUZZED = [k for k in SCENARIO if k not in ("duration_s", "control_period_s")]


def _not_a_long_run(value) -> bool:
    """Junk for duration_s that is not a valid long duration: _JUNK's integers and floats reach
    1e6 s, and with a fuzzed substep_s of 1e-3 s such a file ran for minutes (seen once, in a
    fresh clone's CI run: 10^5 periods of 10^4 RK4 steps each)."""
    return isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 100.0


@st.composite
def scenario_documents(draw) -> dict:
    keys = draw(st.lists(st.sampled_from(_FUZZED), max_size=6, unique=True))
    flat = {key: draw(_value(key)) for key in keys}
    flat["duration_s"] = draw(st.one_of(st.sampled_from([20.0, 50.0, 30]), _JUNK.filter(_not_a_long_run)))
    flat["control_period_s"] = draw(st.sampled_from([10.0, 5.0, 0.0, "10", None]))
    if draw(st.booleans()):
        flat[draw(st.sampled_from(["colour", "tether.colour", "launch_mode"]))] = 1
    return nest(flat)


@settings(max_examples=120, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(document=scenario_documents())
def test_fuzzed_scenario_files_never_trace_back(tmp_path_factory, document: dict) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "s.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    try:
        code = cli.main(["simulate", "--scenario", str(path), "--json"])
    except SystemExit as exit_:
        code = exit_.code
    assert code in (0, 1, 2)


def test_fuzzed_errors_are_one_line_naming_a_key(tmp_path: Path, capsys) -> None:
    """A deterministic sample of the fuzz's refusals: each message starts with the file and
    names a scenario key that the document holds."""
    import random

    generator = random.Random(3)
    refused = 0
    for index in range(60):
        key = generator.choice(_FUZZED)
        value = generator.choice(["x", True, None, [1.0, 2.0, 3.0], {"a": 1}, -1.0e9, math.inf])
        path = tmp_path / f"s{index}.json"
        path.write_text(json.dumps(nest({"duration_s": 20.0, key: value})), encoding="utf-8")
        code, out, err = run_edt(["simulate", "--scenario", str(path)], capsys)
        if code != 2:
            continue
        refused += 1
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"edt simulate: error: scenario file {path}: ")
        assert key.split(".")[0] in lines[0], lines[0]
    assert refused >= 45


# --- the same fuzzed files through `edt launch`: it refuses exactly what edt simulate refuses -


class _WouldStart(Exception):
    """Raised by the stand-in of run_launch: the launcher got past every check."""


@settings(max_examples=120, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(document=scenario_documents())
def test_fuzzed_files_edt_launch_refuses_what_simulate_refuses_with_the_same_line(
        tmp_path_factory, document: dict) -> None:
    """One definition of every value: for each fuzzed file, `edt launch` either refuses it before
    any process would start, with simulate's exit 2 and the same message, or starts the run
    (here: reaches ``run_launch``, which is replaced so that no process starts)."""
    import contextlib
    import io
    import os
    from unittest import mock

    from edt_tether.tools import launch_cli

    path = tmp_path_factory.mktemp("fuzz") / "s.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    simulate_err, launch_err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(simulate_err), contextlib.redirect_stdout(io.StringIO()):
        try:
            simulate_code = cli.main(["simulate", "--scenario", str(path), "--json"])
        except SystemExit as exit_:
            simulate_code = exit_.code
    started = False
    with (mock.patch.object(launch_cli, "run_launch", side_effect=_WouldStart),
          mock.patch.dict(os.environ, {launch_cli.DISCOVERY_PROFILE_VARIABLE: "unused.xml"}),
          contextlib.redirect_stderr(launch_err), contextlib.redirect_stdout(io.StringIO())):
        try:
            launch_code = launch_cli.main([str(path)])
        except _WouldStart:
            started = True
        except SystemExit as exit_:
            launch_code = exit_.code
    assert "Traceback" not in launch_err.getvalue()
    if simulate_code == 2:
        assert not started and launch_code == 2, launch_err.getvalue()
        simulate_line = simulate_err.getvalue().strip().replace("edt simulate: ", "", 1)
        assert launch_err.getvalue().strip().replace("edt launch: ", "", 1) == simulate_line
    else:
        assert started, f"edt simulate ran this file (exit {simulate_code}), edt launch refused it: " \
                        f"{launch_err.getvalue()}"
