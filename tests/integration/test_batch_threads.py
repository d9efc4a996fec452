"""The batch kernel on several threads (``edt reproduce`` runs it so): every case's outcome row
and samples are the same bits as on one thread, whatever the thread count and chunking."""

from __future__ import annotations

import numpy as np
import pytest
from edt_tether.model.errors import ParameterError
from test_batch import LAWS, random_scenario

from edt_tether import batch


@pytest.fixture(scope="module")
def prepared() -> list[batch.PreparedCase]:
    """Random cases of every law and actuator, some failing early (uneven cost per case)."""
    rng = np.random.default_rng(20261219)
    cases = []
    for law in LAWS * 12:
        try:
            cases.append(batch.prepare(random_scenario(rng, law)))
        except ParameterError:
            continue  # no equilibrium: not a kernel case
    return cases


@pytest.mark.parametrize("threads", [2, 3, 7])
def test_threaded_rows_equal_one_thread(prepared, threads: int) -> None:
    serial = batch.run(prepared)
    with batch.kernel_threads(threads):
        threaded = batch.run(prepared)
    np.testing.assert_array_equal(threaded, serial)
    assert len(prepared) >= 40
    assert len({int(row[15]) for row in serial}) >= 2  # some cases end in a failure, some do not


def test_threaded_samples_equal_one_thread(prepared) -> None:
    cases = prepared[:30]
    rows, samples = batch.run_recorded(cases)
    with batch.kernel_threads(2):
        rows_threaded, samples_threaded = batch.run_recorded(cases)
    np.testing.assert_array_equal(rows_threaded, rows)
    assert len({len(s) for s in samples}) >= 3  # several step-count groups and early endings
    for one, other in zip(samples, samples_threaded, strict=True):
        np.testing.assert_array_equal(other, one)


def test_thread_count_is_restored_and_checked() -> None:
    with batch.kernel_threads(2):
        with batch.kernel_threads(1):
            assert batch._THREADS == 1
        assert batch._THREADS == 2
    assert batch._THREADS == 1
    with pytest.raises(ParameterError, match="kernel threads = 0 must be an integer >= 1"):
        with batch.kernel_threads(0):
            pass
