"""The batch kernel: each case's outcome equals simulate() of the same scenario.

Random cases of every law (linear, FL exact, FL previous-step, hybrid) and both actuators,
with dispersed mass, offsets, resistances, gains and potentiometer limits; some diverge, some
start on a straight tether, some lose the current. The kernels are one source, run
interpreted by simulate() and compiled by numba here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model import kernels
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario, build
from edt_tether.simulation import simulate

from edt_tether import batch

CASES_PER_LAW = 60
LAWS = ("linear", "fl-exact", "fl-previous", "hybrid")
#: Summary keys compared as numbers (relative 1e-6), and exactly.
NUMBERS = ("final_error_m", "y_peak_to_peak_after_maneuver_m", "res_total_min_ohm", "res_total_max_ohm",
           "res_u_commanded_min_ohm", "target_x_m", "target_y_m", "current_max_abs_a")
EXACT = ("ok", "converged", "failure", "controller", "steps", "infeasible_command_count",
         "authority_lost_count", "current_limited_count")


def random_scenario(rng: np.random.Generator, law: str) -> Scenario:
    """A short run (2,000 - 16,000 s) of ``law`` with dispersed values, some of them extreme."""
    quadrant = int(rng.choice([3, 4]))
    values = {
        "controller": "fl" if law.startswith("fl") else law,
        "implicit_fl": law != "fl-previous",
        "quadrant": quadrant,
        "from_res_u_ohm": float(rng.choice([0.0, 10.0, 30.0, 50.0])),
        "to_res_u_ohm": float(rng.choice([10.0, 50.0, 80.0])),
        "maneuver_time_s": float(rng.uniform(1000.0, 8000.0)),
        "control_period_s": float(rng.choice([5.0, 10.0, 20.0])),
        "initial_offset_m": [float(v) for v in rng.normal(0.0, 300.0, 2)],
        "k1_per_s": float(rng.uniform(5e-3, 2e-2)),
        "k2_per_s2": float(rng.uniform(1e-5, 5e-5)),
        "switch_radius_m": float(rng.uniform(100.0, 1500.0)),
        "divergence_error_m": float(rng.uniform(300.0, 3000.0)),
        "actuator": str(rng.choice(["ideal", "potentiometer"])),
        "potentiometer": {"min_ohm": float(rng.uniform(0.0, 20.0)),
                          "max_ohm": float(rng.uniform(60.0, 400.0)),
                          "rate_limit_ohm_s": float(rng.uniform(0.05, 20.0)),
                          "time_constant_s": float(rng.uniform(0.0, 20.0)),
                          "quantization_ohm": float(rng.choice([0.0, 0.1, 1.0]))},
        "tether": {"subsatellite_mass_kg": float(rng.uniform(25.0, 45.0)),
                   "max_current_a": float(rng.choice([0.0, 0.0, 2.0, 6.0]))},
    }
    values["duration_s"] = values["maneuver_time_s"] + float(rng.uniform(1000.0, 8000.0))
    if law == "linear":
        values["to_res_u_ohm"] = values["from_res_u_ohm"]
        values["poles_per_s"] = sorted(float(p) for p in -rng.uniform(5e-4, 5e-3, 4))
    extreme = rng.uniform()
    if extreme < 0.05:
        values["initial_offset_m"] = [0.0, -1500.0]  # beyond the tether's reach: straight at t = 0
    elif extreme < 0.1:
        values["to_quadrant"] = 7 - quadrant  # across x = 0: zero current on the way
    elif extreme < 0.12:
        values["tether"]["subsatellite_mass_kg"] = 15.0  # the 10 ohm family ends near 23 kg
        values["from_res_u_ohm"] = 10.0
    return Scenario.from_dict(values)


def offline(scenario: Scenario) -> dict:
    """simulate()'s summary, or what `edt simulate` reports for a scenario without an equilibrium."""
    try:
        setup = build(scenario)
    except ParameterError as error:
        return {"ok": False, "converged": False, "failure": str(error)}
    return simulate(setup).summary()


@pytest.fixture(scope="module")
def cases() -> list[tuple[Scenario, dict, dict]]:
    """(scenario, simulate()'s summary, the batch's summary) for every random case."""
    rng = np.random.default_rng(20261217)
    scenarios = [random_scenario(rng, law) for law in LAWS for _ in range(CASES_PER_LAW)]
    compiled = batch.simulate_many(scenarios)
    return [(scenario, offline(scenario), summary)
            for scenario, summary in zip(scenarios, compiled, strict=True)]


def test_cases_cover_every_law_actuator_and_ending(cases) -> None:
    kinds = {(s.controller, s.implicit_fl or s.controller == "linear", s.actuator) for s, _, _ in cases}
    assert len(kinds) == 8  # linear, fl exact, fl previous, hybrid x ideal, potentiometer
    failures = [offline["failure"] or "" for _, offline, _ in cases]
    assert sum(f.startswith("diverged") for f in failures) >= 3
    assert sum(f.startswith("controller at t = 0 s") for f in failures) >= 3
    assert sum("ZeroCurrentError" in f for f in failures) >= 1
    assert sum(offline["converged"] for _, offline, _ in cases) >= 20
    assert sum(offline.get("current_limited_count", 0) > 0 for _, offline, _ in cases) >= 5
    assert sum(offline["infeasible_command_count"] > 0 for _, offline, _ in cases if "steps" in offline) >= 5
    assert sum("has no relative equilibrium" in f for f in failures) >= 1


def test_each_case_equals_simulate(cases) -> None:
    for scenario, offline, compiled in cases:
        if "steps" not in offline:  # no equilibrium: no run
            assert compiled == offline
            continue
        for key in EXACT:
            assert compiled[key] == offline[key], (key, scenario)
        for key in NUMBERS:
            if offline[key] is None:
                assert compiled[key] is None, (key, scenario)
            else:
                assert compiled[key] == pytest.approx(offline[key], rel=1e-6, abs=1e-9), (key, scenario)
        if offline["final_state"] is None:
            assert compiled["final_state"] is None
        else:
            np.testing.assert_allclose(compiled["final_state"], offline["final_state"], rtol=0, atol=1e-6)
        switch = offline["hybrid_switch_time_s"]
        assert compiled["hybrid_switch_time_s"] == switch, scenario


def test_interpreted_batch_is_bit_equal_to_simulate() -> None:
    """Same source, same arithmetic: the kernel's loop run by CPython gives simulate()'s numbers."""
    rng = np.random.default_rng(5)
    scenarios = [random_scenario(rng, law) for law in LAWS]
    prepared = [batch.prepare(s) for s in scenarios]
    rows = batch.run(prepared, compiled=False)
    for scenario, case, row in zip(scenarios, prepared, rows, strict=True):
        offline = simulate(scenario).summary()
        assert batch.summary(case, row)["final_state"] == offline["final_state"]


def test_a_law_that_returns_a_non_finite_res_u_ends_the_batch_case_as_it_ends_simulate(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Phase 2's guard against a defective law is in the kernel too: same step, same sentence."""
    batch.compiled_kernels()  # built from the module as it is (a scheduled law verifies on them)
    law_command = kernels.law_command

    def defective(c, law, state, time_s, *position):
        out, state = law_command(c, law, state, time_s, *position)
        return (out._replace(res_u_ohm=math.nan) if time_s >= 30.0 else out), state

    monkeypatch.setattr(kernels, "law_command", defective)
    for controller in ("hybrid", "scheduled"):  # the laws whose scalar path calls law_command
        scenario = Scenario(controller=controller, duration_s=200.0)
        offline = simulate(scenario).summary()
        case = batch.prepare(scenario)
        outcome = batch.summary(case, batch.run([case], compiled=False)[0])
        assert offline["failure"] == "controller at t = 30 s: the law returned Res_u = nan"
        assert (outcome["failure"], outcome["steps"]) == (offline["failure"], offline["steps"]) == \
            (offline["failure"], 3)


def _random_inputs(rng: np.random.Generator, count: int):
    c = batch.prepare(Scenario()).constants
    for _ in range(count):
        x, y = rng.uniform(-4900.0, 4900.0), rng.uniform(-4900.0, -100.0)
        yield c, float(x), float(rng.normal(0, 0.3)), float(y), float(rng.normal(0, 0.3)), \
            float(rng.uniform(40.0, 400.0))


def test_compiled_kernels_equal_the_interpreted_ones_at_random_states() -> None:
    compiled = batch.compiled_kernels()
    rng = np.random.default_rng(11)
    checked = 0
    for c, x, xd, y, yd, res in _random_inputs(rng, 300):
        a = kernels.accelerations(c, x, y, xd, yd, res, math.pi)
        b = compiled.accelerations(c, x, y, xd, yd, res, math.pi)
        assert a[3] == b[3]
        if a[3] == kernels.OK:
            checked += 1
            assert a[:3] == pytest.approx(b[:3], rel=1e-12, abs=1e-18)
            advanced = kernels.rk4_advance(c, x, xd, y, yd, res, 10.0, 5.0, math.pi)
            np.testing.assert_allclose(compiled.rk4_advance(c, x, xd, y, yd, res, 10.0, 5.0, math.pi)[:4],
                                       advanced[:4], rtol=1e-12, atol=1e-12)
    assert checked > 150
    pot = kernels.PotentiometerSettings(5.0, 500.0, 2.0, 3.0, 0.1)
    for command in rng.uniform(-100.0, 800.0, 100):
        assert compiled.potentiometer_update(pot, 50.0, float(command), 10.0) == \
            kernels.potentiometer_update(pot, 50.0, float(command), 10.0)


def test_compiled_references_equal_the_interpreted_ones_to_the_bit() -> None:
    """The maneuver references enter every FL command: tau**3 (libm's pow interpreted, numba's
    repeated product compiled) once made x_ref differ by an ulp and a failure sentence by a digit."""
    compiled = batch.compiled_kernels()
    rng = np.random.default_rng(12)
    for start, end, duration, t0, t in zip(rng.uniform(-3000, 3000, 500), rng.uniform(-3000, 3000, 500),
                                           rng.uniform(1.0, 60000.0, 500), rng.uniform(0.0, 100.0, 500),
                                           rng.uniform(-100.0, 60000.0, 500), strict=True):
        for name in ("quintic_reference", "cubic_reference"):
            args = (float(start), float(end), float(duration), float(t0), float(t))
            assert getattr(compiled, name)(*args) == getattr(kernels, name)(*args), (name, args)


def test_compiled_polish_gives_the_interpreted_equilibria_to_the_bit() -> None:
    """batch.compiled_polish (the equilibria of every prepared case) against the interpreted
    polish of ``edt simulate``, over the dispersed masses of a campaign."""
    from edt_tether.model.equilibria import equilibrium_in_quadrant

    solved = 0
    for res_u_ohm in (5.0, 10.0, 30.0, 50.0, 80.0):
        for quadrant in (3, 4):
            for mass_kg in (27.0, 30.0, 33.0):
                tether = TetherParameters(subsatellite_mass_kg=mass_kg)
                interpreted = equilibrium_in_quadrant(res_u_ohm, quadrant, tether)
                compiled = equilibrium_in_quadrant(res_u_ohm, quadrant, tether, batch.compiled_polish())
                assert (compiled.x_m, compiled.y_m) == (interpreted.x_m, interpreted.y_m), res_u_ohm
                solved += 1
    assert solved == 30


def test_a_case_without_an_equilibrium_is_a_result_not_an_exception() -> None:
    heavy = Scenario(tether=TetherParameters(subsatellite_mass_kg=20000.0))
    summaries = batch.simulate_many([Scenario(), heavy])
    assert summaries[0]["ok"] and summaries[0]["converged"]
    assert summaries[1]["ok"] is False and summaries[1]["converged"] is False
    assert summaries[1]["failure"] == "from_res_u_ohm = 10 ohm has no relative equilibrium in quadrant 3"


def test_a_second_process_waits_for_the_compile_lock() -> None:
    """While one process holds the kernels' compile lock, another's compile waits for it
    (make test's background warm-up and its workers, a campaign's workers on a fresh host)."""
    import subprocess
    import sys
    import time

    waiter = [sys.executable, "-c", "from edt_tether.batch import _compile_lock\n"
              "print('waiting', flush=True)\nwith _compile_lock():\n    print('locked', flush=True)"]
    with batch._compile_lock():
        process = subprocess.Popen(waiter, stdout=subprocess.PIPE, text=True)
        assert process.stdout.readline() == "waiting\n"
        time.sleep(1.0)
        assert process.poll() is None, "the second process took the lock while it was held"
    out, _ = process.communicate(timeout=30)
    assert (process.returncode, out) == (0, "locked\n")
