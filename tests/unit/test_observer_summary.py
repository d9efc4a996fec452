"""`edt launch`'s summary values the observer computes (tools/observer.py), without rclpy."""

from __future__ import annotations

import json

import pytest
from edt_tether.tools.observer import steps_per_wall_s


def test_steps_per_s_is_steps_over_the_observed_wall_time() -> None:
    assert steps_per_wall_s(301, 0.602) == pytest.approx(500.0, rel=1e-12)


def test_a_run_without_a_wall_interval_has_a_null_rate_and_its_summary_is_strict_json() -> None:
    """Seen in a loaded CI-style run: no ActuatorState received, so no wall interval; the rate
    was inf and ``--summary`` held ``Infinity``, which strict JSON readers refuse."""
    assert steps_per_wall_s(0, 0.0) is None
    assert steps_per_wall_s(301, 0.0) is None
    text = json.dumps({"steps": 0, "steps_per_s": steps_per_wall_s(0, 0.0)}, allow_nan=False)
    assert json.loads(text)["steps_per_s"] is None
