"""batch.simulation_result: the SimulationResult of a recorded batch case, built column by
column with the kernel's running totals, equals the one SimulationResult.record() builds sample
by sample with the totals added up from the samples (the path ``edt reproduce`` used before)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from edt_tether.control.base import ControlOutput
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import build
from edt_tether.simulation import SimulationResult
from test_batch import LAWS, random_scenario

from edt_tether import batch

SAMPLE_LISTS = ("time_s", "states", "res_u_commanded_ohm", "res_u_applied_ohm", "x_ref_m", "modes",
                "authority", "current_limited")


def recorded_one_by_one(setup, samples: np.ndarray) -> SimulationResult:
    """The result as record() makes it, one sample at a time (no kernel totals)."""
    result = SimulationResult(setup)
    for sample in samples:
        command = ControlOutput(float(sample[5]), int(sample[8]), float(sample[7]), 0.0, bool(sample[9]),
                                bool(sample[10]))
        result.record(float(sample[0]), (float(sample[1]), float(sample[2]), float(sample[3]),
                                         float(sample[4])), command, float(sample[6]))
    return result


def same_numbers(first: tuple, second: tuple) -> bool:
    """Equal field by field, NaN equal to NaN."""
    return all(a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))
               for a, b in zip(first, second, strict=True))


@pytest.fixture(scope="module")
def recorded():
    rng = np.random.default_rng(20261220)
    setups, cases = [], []
    for law in LAWS * 10:
        try:
            setup = build(random_scenario(rng, law))
        except ParameterError:
            continue
        setups.append(setup)
        cases.append(batch.prepare_setup(setup))
    rows, samples = batch.run_recorded(cases)
    return list(zip(setups, cases, rows, samples, strict=True))


def test_columns_equal_record_one_by_one(recorded) -> None:
    assert len(recorded) >= 30
    for setup, case, row, samples in recorded:
        fast = batch.simulation_result(setup, case, row, samples)
        slow = recorded_one_by_one(setup, samples)
        for name in SAMPLE_LISTS:
            assert getattr(fast, name) == getattr(slow, name), name
        if fast.modes:
            assert (type(fast.time_s[0]), type(fast.modes[0]), type(fast.authority[0])) == (float, int, bool)


def test_kernel_totals_equal_the_totals_of_the_samples(recorded) -> None:
    endings = set()
    for setup, case, row, samples in recorded:
        result = batch.simulation_result(setup, case, row, samples)
        assert result.recorded_totals is not None
        from_samples = dataclasses.replace(result, recorded_totals=None).totals()
        assert same_numbers(tuple(result.totals()), tuple(from_samples)), case.scenario
        assert result.summary() == dataclasses.replace(result, recorded_totals=None).summary()
        endings.add(result.failure is None)
    assert endings == {True, False}  # runs that end early are among them
