"""Quintic minimum-jerk reference x_Ad(t)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.control.reference import QuinticReference
from edt_tether.model.errors import ParameterError

START, END, DURATION, T0 = 1154.1, 3434.2, 30000.0, 500.0


@pytest.fixture(scope="module")
def reference() -> QuinticReference:
    return QuinticReference(START, END, DURATION, T0)


def test_endpoints(reference: QuinticReference) -> None:
    assert reference.end_time_s == T0 + DURATION
    begin, finish = reference(T0), reference(T0 + DURATION)
    assert begin == (pytest.approx(START, abs=1e-12), 0.0, 0.0)
    assert finish.x_m == pytest.approx(END, rel=1e-15)
    assert finish.x_dot_m_s == pytest.approx(0.0, abs=1e-15)
    assert finish.x_ddot_m_s2 == pytest.approx(0.0, abs=1e-15)


def test_held_outside_the_maneuver(reference: QuinticReference) -> None:
    assert reference(T0 - 1000.0) == (START, 0.0, 0.0)
    before = reference(-1e9)
    after = reference(T0 + DURATION + 1e6)
    assert before.x_m == START and before.x_dot_m_s == 0.0
    assert after.x_m == pytest.approx(END, rel=1e-15) and after.x_dot_m_s == 0.0 and after.x_ddot_m_s2 == 0.0


def test_midpoint_and_symmetry(reference: QuinticReference) -> None:
    mid = reference(T0 + DURATION / 2)
    assert mid.x_m == pytest.approx(0.5 * (START + END), rel=1e-14)
    # peak velocity of the minimum-jerk profile: 15/8 of the mean velocity
    assert mid.x_dot_m_s == pytest.approx(1.875 * (END - START) / DURATION, rel=1e-14)
    assert mid.x_ddot_m_s2 == pytest.approx(0.0, abs=1e-18)
    for tau in (0.1, 0.3, 0.45):
        early, late = reference(T0 + tau * DURATION), reference(T0 + (1 - tau) * DURATION)
        assert early.x_m - START == pytest.approx(END - late.x_m, rel=1e-12)
        assert early.x_dot_m_s == pytest.approx(late.x_dot_m_s, rel=1e-12)
        assert early.x_ddot_m_s2 == pytest.approx(-late.x_ddot_m_s2, rel=1e-12)


@pytest.mark.parametrize("tau", np.linspace(0.02, 0.98, 13))
def test_derivatives_match_finite_differences(reference: QuinticReference, tau: float) -> None:
    t, h = T0 + tau * DURATION, 0.1
    plus, minus, here = reference(t + h), reference(t - h), reference(t)
    velocity_fd = (plus.x_m - minus.x_m) / (2 * h)
    accel_fd = (plus.x_dot_m_s - minus.x_dot_m_s) / (2 * h)
    wide = 10.0
    accel_fd2 = (reference(t + wide).x_m - 2 * here.x_m + reference(t - wide).x_m) / wide**2
    speed_scale = (END - START) / DURATION
    accel_scale = speed_scale / DURATION
    assert here.x_dot_m_s == pytest.approx(velocity_fd, abs=1e-8 * speed_scale)
    assert here.x_ddot_m_s2 == pytest.approx(accel_fd, abs=1e-7 * accel_scale)
    assert here.x_ddot_m_s2 == pytest.approx(accel_fd2, abs=1e-4 * accel_scale)


def test_continuity_at_the_ends(reference: QuinticReference) -> None:
    for edge in (T0, T0 + DURATION):
        a, b = reference(edge - 1e-6), reference(edge + 1e-6)
        assert abs(a.x_m - b.x_m) < 1e-9
        assert abs(a.x_dot_m_s - b.x_dot_m_s) < 1e-12
        assert abs(a.x_ddot_m_s2 - b.x_ddot_m_s2) < 1e-12


def test_monotone(reference: QuinticReference) -> None:
    xs = [reference(t).x_m for t in np.linspace(T0, T0 + DURATION, 301)]
    assert all(b >= a for a, b in zip(xs, xs[1:], strict=False))


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"duration_s": 0.0}, "duration_s"),
    ({"duration_s": -5.0}, "duration_s"),
    ({"duration_s": math.inf}, "duration_s"),
    ({"start_m": math.nan}, "start_m"),
    ({"end_m": math.inf}, "end_m"),
    ({"start_time_s": math.nan}, "start_time_s"),
])
def test_invalid_arguments(kwargs: dict, name: str) -> None:
    values = {"start_m": START, "end_m": END, "duration_s": DURATION, "start_time_s": 0.0}
    values.update(kwargs)
    with pytest.raises(ParameterError, match=name):
        QuinticReference(**values)
