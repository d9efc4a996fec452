"""FieldCheck (the nodes' per-step message checks) refuses what bad_fields refuses, with its reason."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from edt_tether.protocol.checks import FieldCheck, bad_fields
from hypothesis import given
from hypothesis import strategies as st

FIELDS = ("a", "b", "c")
NON_NEGATIVE = ("b",)
#: Every float, the edges included: the fast path must never accept what the field loop refuses.
ANY_FLOAT = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                      st.sampled_from([0.0, -0.0, 1.7e308, -1.7e308, math.inf, -math.inf, math.nan, 5e-324]))


@given(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT, st.sampled_from([math.inf, 1.0e6, 0.0]))
def test_field_check_gives_the_reason_of_bad_fields(a: float, b: float, c: float, limit: float) -> None:
    msg = SimpleNamespace(a=a, b=b, c=c)
    assert FieldCheck(FIELDS, NON_NEGATIVE)(msg, limit) == bad_fields(msg, FIELDS, NON_NEGATIVE, limit)


def test_finite_fields_whose_sum_overflows_are_accepted() -> None:
    msg = SimpleNamespace(a=1.7e308, b=1.7e308, c=0.0)
    assert math.isinf(msg.a + msg.b)
    assert FieldCheck(FIELDS, NON_NEGATIVE)(msg) is None


@pytest.mark.parametrize(("values", "reason"), [
    ((1.0, -0.5, 2.0), "b = -0.5 is negative"),
    ((math.nan, 1.0, 2.0), "a = nan is not finite"),
    ((1.0, 1.0, -math.inf), "c = -inf is not finite"),
    ((1.0, 2.0e6, 0.0), "b = 2000000.0 is beyond +-1e+06"),
])
def test_a_refusal_names_the_first_bad_field(values: tuple[float, float, float], reason: str) -> None:
    msg = SimpleNamespace(**dict(zip(FIELDS, values, strict=True)))
    assert FieldCheck(FIELDS, NON_NEGATIVE)(msg, 1.0e6) == reason


def test_a_single_field_is_checked_too() -> None:
    check = FieldCheck(("a",), ("a",))
    assert check(SimpleNamespace(a=3.0)) is None
    assert check(SimpleNamespace(a=-3.0)) == "a = -3.0 is negative"
    assert check(SimpleNamespace(a=3.0), 1.0) == "a = 3.0 is beyond +-1"


def test_non_negative_fields_must_be_checked_fields() -> None:
    with pytest.raises(ValueError, match="non_negative"):
        FieldCheck(("a",), ("b",))
