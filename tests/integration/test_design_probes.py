"""The design study's probe radii, computed ring by ring with repeated kernel inputs run once
(design_study._probe_radii), equal the radii of running every probe of every set."""

from __future__ import annotations

import numpy as np
import pytest
from edt_tether.analysis import design_study
from edt_tether.control import domain
from edt_tether.control.scheduled import probe_scenarios, verified_radius_m

from edt_tether import batch


def every_probe_radius(sets) -> list[float]:
    """The radius of each set from all its probes (the computation _probe_radii replaced)."""
    flat = [case for cases in sets for case in cases]
    rows = batch.run(flat)
    settled = [domain.verdict(batch.summary(case, row)).settled for case, row in zip(flat, rows, strict=True)]
    size = len(sets[0])
    return [verified_radius_m(settled[i * size:(i + 1) * size]) for i in range(len(sets))]


@pytest.fixture(scope="module")
def sets():
    """Probe sets of both gains along part of the family (radii from 0 to 500 m), one set twice."""
    keys = [(r, q, g) for g in ("poles", "designed") for q in (3, 4) for r in (0.0, 50.0, 300.0)]
    made = [[batch.prepare(s) for s in probe_scenarios(design_study._hold(r, q, g), r, r)]
            for r, q, g in keys]
    return made + [made[0]]


def test_rounds_and_repeats_give_the_radii_of_every_probe(sets) -> None:
    known: dict[bytes, np.ndarray] = {}
    radii = design_study._probe_radii(sets, known)
    expected = every_probe_radius(sets)
    assert radii == expected
    assert len(set(expected)) >= 3  # sets that stop at different rings
    probes = sum(len(cases) for cases in sets)
    assert len(known) < probes - len(sets[0])  # the repeated set and the rings beyond a failure were skipped


def test_known_outcomes_are_reused_across_calls(sets) -> None:
    known: dict[bytes, np.ndarray] = {}
    first = design_study._probe_radii(sets[:2], known)
    count = len(known)
    assert design_study._probe_radii(sets[:2], known) == first
    assert len(known) == count


def test_equal_kernel_inputs_mean_equal_bytes_and_outcome(sets) -> None:
    case = sets[0][3]
    copy = batch.prepare(case.scenario)
    assert copy.law is not case.law  # built again, not shared
    same, other_offset, shared_law = batch.kernel_input_bytes([copy, sets[0][4], case])
    assert same == shared_law
    assert other_offset != same
    np.testing.assert_array_equal(batch.run([copy]), batch.run([case]))


def test_tables_of_shared_settings_equal_tables_of_copies(sets) -> None:
    """_table flattens an object shared by many cases once; the table is that of fresh copies."""
    law = sets[0][0].law
    cases = [case._replace(law=law) for case in sets[0][:10]]  # one law object, as in the gain search
    copies = [case._replace(law=law._replace(), constants=case.constants._replace()) for case in cases]
    assert copies[0].law is not copies[1].law and copies[0].law == law
    for shared, fresh in zip(batch._case_tables(cases), batch._case_tables(copies), strict=True):
        np.testing.assert_array_equal(shared, fresh)
