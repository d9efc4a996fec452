"""One definition of every value: types, ranges, the YAML reading, the docs table."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario
from edt_tether.settings import SCENARIO, Setting, load_yaml, validate_scenario_values

from edt_tether import settings

DOCS = Path(__file__).resolve().parents[2] / "docs" / "cli.md"
MASS = SCENARIO["tether.subsatellite_mass_kg"]


def test_docs_table_equals_the_definitions() -> None:
    table = settings.table_markdown(SCENARIO.values(), settings.flatten(Scenario().to_dict()))
    assert table.count("\n| `") == len(SCENARIO)
    assert table in DOCS.read_text(encoding="utf-8"), f"docs/cli.md is out of date; paste:\n{table}"


def test_every_scenario_field_and_tether_parameter_has_a_definition() -> None:
    from dataclasses import fields

    from edt_tether.actuator import PotentiometerConfig

    keys = {f.name for f in fields(Scenario) if f.name not in settings.NESTED}
    keys |= {f"tether.{f.name}" for f in fields(TetherParameters)}
    keys |= {f"potentiometer.{f.name}" for f in fields(PotentiometerConfig)}
    assert keys == set(SCENARIO)


@pytest.mark.parametrize(("value", "canonical"), [(30, 30.0), (30.0, 30.0), (1e5, 1e5), (1e-9, 1e-9)])
def test_a_number_takes_an_int_or_a_float(value, canonical) -> None:
    result = MASS.validate(value)
    assert result == canonical and isinstance(result, float)


@pytest.mark.parametrize("value", ["30", True, None, [30.0], {"kg": 30.0}, math.nan, math.inf, 0.0, -1.0,
                                   2e5])
def test_a_number_refuses_everything_else_naming_the_key(value) -> None:
    with pytest.raises(ParameterError) as info:
        MASS.validate(value)
    assert str(info.value).startswith("tether.subsatellite_mass_kg = ")
    assert str(info.value).endswith("must be a number in (0, 100000] kg")


@pytest.mark.parametrize(("key", "value", "allowed"), [
    ("quadrant", 3.0, "one of 3, 4"), ("quadrant", "3", "one of 3, 4"), ("quadrant", True, "one of 3, 4"),
    ("quadrant", 5, "one of 3, 4"), ("implicit_fl", 1, "true or false"),
    ("implicit_fl", "yes", "true or false"),
    ("controller", "pid", "one of 'linear', 'fl', 'hybrid', 'scheduled'"),
    ("controller", 1, "one of 'linear', 'fl', 'hybrid', 'scheduled'"),
    ("initial_offset_m", [1.0], "2 numbers, each in [-1e+06, 1e+06] m"),
    ("initial_offset_m", [1.0, "2"], "2 numbers, each in [-1e+06, 1e+06] m"),
    ("initial_offset_m", {"x": 1.0}, "2 numbers, each in [-1e+06, 1e+06] m"),
    ("poles_per_s", [-1e-3, -2e-3, -3e-3, 0.0], "4 numbers, each in [-10, 0) 1/s"),
    ("to_quadrant", 2, "null or one of 3, 4"),
    ("tether.max_current_a", -1.0, "0 (no limit) or a number in (0, 1000] A"),
    ("k1_per_s", 0.0, "a number in (0, 1000] 1/s"),
])
def test_refusals_say_what_is_allowed(key: str, value, allowed: str) -> None:
    with pytest.raises(ParameterError, match=f"^{key} = .* must be {re.escape(allowed)}$"):
        SCENARIO[key].validate(value)


def test_off_values_nulls_and_bounds_are_accepted() -> None:
    assert SCENARIO["tether.max_current_a"].validate(0) == 0.0
    assert SCENARIO["tether.max_current_a"].validate(1e3) == 1e3
    assert SCENARIO["to_quadrant"].validate(None) is None
    assert SCENARIO["initial_offset_m"].validate([1, -2]) == (1.0, -2.0)
    assert SCENARIO["tether.min_current_a"].validate(0.0) == 0.0


def test_yaml_reads_numbers_as_ros_2_parameter_files_do() -> None:
    document = load_yaml("a: 1.0e9\nb: 1e-3\nc: '1.0e9'\nd: .inf\ne: 3\nf: 1_000\ng: -2.5E+3\nh: true\n")
    assert document == {"a": 1e9, "b": 1e-3, "c": "1.0e9", "d": math.inf, "e": 3, "f": 1000, "g": -2500.0,
                        "h": True}
    assert isinstance(document["e"], int)


@pytest.mark.parametrize(("text", "value"), [("1e9", 1e9), ("30", 30.0), ("-2.5e-3", -2.5e-3)])
def test_parse_reads_a_flag_text(text: str, value: float) -> None:
    parsed = Setting("x", float, "", low=-1e10, high=1e10).parse(text)
    assert parsed == value and isinstance(parsed, float)
    assert SCENARIO["quadrant"].parse("4") == 4
    with pytest.raises(ParameterError, match="quadrant = 4.0 must be one of 3, 4"):
        SCENARIO["quadrant"].parse("4.0")


@pytest.mark.parametrize(("values", "message"), [
    ({"tether": 30}, "tether must be a mapping of tether.* keys, got 30"),
    ({"duration_s": {"value": 10}}, "duration_s = {'value': 10}: a mapping where a value belongs"),
    ({"tether": {"mass": 30}}, "tether.mass: unknown scenario key"),
    ({"colour": "red"}, "colour: unknown scenario key"),
    ({"tether": {"subsatellite_mass_kg": "30"}}, "tether.subsatellite_mass_kg = '30' must be a number"),
])
def test_scenario_values_refuse_wrong_shapes_naming_the_key(values: dict, message: str) -> None:
    with pytest.raises(ParameterError) as info:
        validate_scenario_values(values, "file s.yaml: ")
    assert str(info.value).startswith("file s.yaml: ") and message in str(info.value)


@pytest.mark.parametrize(("values", "message"), [
    # found by tests/integration/test_bad_inputs.py's fuzzing: a TypeError traceback before
    ({"duration_s": {"": 0, ".": 0}},
     "duration_s.: a key and each of its dotted parts must not be empty"),
    ({"duration_s": 5, "duration_s.x": 1},
     "duration_s: given both as a value and as a mapping (with duration_s.x)"),
    ({"duration_s.x": 1, "duration_s": 5}, "duration_s: given both as a value and as a mapping"),
    ({"tether": {"subsatellite_mass_kg": 30}, "tether.subsatellite_mass_kg": 31},
     "tether.subsatellite_mass_kg: given twice (as a dotted key and inside a mapping)"),
    ({"": 1}, "(empty key): a key and each of its dotted parts must not be empty"),
])
def test_ambiguous_keys_are_refused_naming_the_key(values: dict, message: str) -> None:
    with pytest.raises(ParameterError) as info:
        Scenario.from_dict(values, "file s.yaml: ")
    assert str(info.value) == f"file s.yaml: {message}"


def test_the_run_length_is_bounded() -> None:
    with pytest.raises(ParameterError, match="duration_s = 1e\\+08 s is 10000000 control steps of 10 s; "
                       "at most 1000000 are allowed"):
        Scenario(duration_s=1.0e8)
    assert Scenario(duration_s=1.0e7).step_count == settings.MAX_STEPS


def test_dataclasses_canonicalise_ints() -> None:
    assert Scenario(from_res_u_ohm=10).from_res_u_ohm == 10.0
    assert isinstance(TetherParameters(subsatellite_mass_kg=30).subsatellite_mass_kg, float)
