"""The drawn tether (edt_tether.viz) and its standard messages (edt_tether.nodes.standard_messages).

The arc is checked against the geometry of Eqs. (19)-(21) computed here independently: every
point at the radius R_t = d / (2 sin alpha) from the centre, the ends at B and A, the bulge on
the side opposite to the inward normal -sgn(I) p_AB_hat x k_hat, the tangent at A along the
direction the tension pulls A (Eq. 18), and, for a state of the model, the radius the model
reports.
"""

from __future__ import annotations

import math

import pytest
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.parameters import TetherParameters

from edt_tether import viz

TOLERANCE_M = 1.0e-9
#: (x_A, y_A, alpha, sgn I): the paper's quadrant-3 and quadrant-4 equilibria, a small and a
#: large bend (alpha > pi/2: more than half a circle), both signs of the current.
CASES = [
    (1154.1, -3597.7, 0.35, 1),
    (-1154.1, -3597.7, 0.35, -1),
    (3434.2, -3025.7, 1.2, 1),
    (2000.0, 1500.0, 2.6, -1),
    (-3000.0, 400.0, 1.0e-4, 1),
]


def _center_and_radius(x: float, y: float, alpha: float, sign: int) -> tuple[float, float, float]:
    """Centre on the inward normal -sgn(I) p_hat x k_hat (Eq. 19) at R cos(alpha) from the middle."""
    chord = math.hypot(x, y)
    radius = chord / (2.0 * math.sin(alpha))  # Eq. (21)
    normal_x, normal_y = -sign * (y / chord), -sign * (-x / chord)  # -sgn(I) (p_hat x k_hat)
    return (x / 2 + radius * math.cos(alpha) * normal_x, y / 2 + radius * math.cos(alpha) * normal_y,
            radius)


@pytest.mark.parametrize(("x", "y", "alpha", "sign"), CASES)
def test_points_lie_on_the_arc_and_end_at_b_and_a(x: float, y: float, alpha: float, sign: int) -> None:
    points = viz.arc_points(x, y, alpha, sign, segments=40)
    assert len(points) == 41
    assert points[0] == (0.0, 0.0)
    assert abs(points[-1].x_m - x) <= TOLERANCE_M and abs(points[-1].y_m - y) <= TOLERANCE_M
    cx, cy, radius = _center_and_radius(x, y, alpha, sign)
    center = viz.arc_center(x, y, alpha, sign)
    assert math.hypot(center.x_m - cx, center.y_m - cy) <= 1.0e-9 * max(1.0, radius)
    for p in points:
        # relative to R: R is 1.5e7 m at alpha = 1e-4, where 1e-9 m is below the round-off of R itself
        assert abs(math.hypot(p.x_m - cx, p.y_m - cy) - radius) <= TOLERANCE_M * max(1.0, radius / 1.0e4)
    # equal steps along the arc: each chord of a step is 2 R sin(alpha / segments)
    steps = [math.dist(a, b) for a, b in zip(points, points[1:], strict=False)]
    assert max(steps) - min(steps) <= 1.0e-9 * max(steps)
    assert math.isclose(steps[0], 2.0 * radius * math.sin(alpha / 40), rel_tol=1.0e-12)


@pytest.mark.parametrize(("x", "y", "alpha", "sign"), CASES)
def test_the_arc_bends_away_from_the_inward_normal_and_leaves_a_along_the_tension(
        x: float, y: float, alpha: float, sign: int) -> None:
    points = viz.arc_points(x, y, alpha, sign, segments=1000)
    chord = math.hypot(x, y)
    middle = points[500]
    normal = (-sign * y / chord, sign * x / chord)  # -sgn(I) p_hat x k_hat, Eq. (19)
    # the middle of the arc lies R (1 - cos alpha) on the outer side, against the inward normal
    radius = chord / (2.0 * math.sin(alpha))
    offset = (middle.x_m - x / 2) * normal[0] + (middle.y_m - y / 2) * normal[1]
    assert math.isclose(offset, -radius * (1.0 - math.cos(alpha)), rel_tol=1.0e-9, abs_tol=1.0e-9)
    # the tension pulls A along -u, u = cos(alpha) p_hat + sin(alpha) p_perp (Eq. 18)
    pull = (-(math.cos(alpha) * x / chord + math.sin(alpha) * normal[0]),
            -(math.cos(alpha) * y / chord + math.sin(alpha) * normal[1]))
    # the chord to the neighbouring point turns from the tangent by half its arc angle, alpha / 1000
    tangent = (points[-2].x_m - points[-1].x_m, points[-2].y_m - points[-1].y_m)
    cos_angle = (tangent[0] * pull[0] + tangent[1] * pull[1]) / math.hypot(*tangent)
    assert math.isclose(cos_angle, math.cos(alpha / 1000), abs_tol=1.0e-9)


def test_a_tether_without_current_or_bend_is_the_chord() -> None:
    for alpha, sign in ((0.7, 0), (0.0, 1)):
        points = viz.arc_points(300.0, -400.0, alpha, sign, segments=4)
        assert points == [(0.0, 0.0), (75.0, -100.0), (150.0, -200.0), (225.0, -300.0), (300.0, -400.0)]
    with pytest.raises(ValueError, match="straight tether"):
        viz.arc_center(300.0, -400.0, 0.7, 0)


@pytest.mark.parametrize(("args", "message"), [
    ((math.nan, 1.0, 0.3, 1), "position of A must be finite"),
    ((1.0, 1.0, math.pi, 1), r"alpha_rad must be in \[0, pi\), got 3.14"),
    ((1.0, 1.0, -0.1, 1), r"alpha_rad must be in \[0, pi\)"),
    ((1.0, 1.0, 0.3, 2), "current_sign must be -1, 0 or 1, got 2"),
])
def test_bad_values_are_refused_with_the_name_of_the_value(args: tuple, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        viz.arc_points(*args)
    with pytest.raises(ValueError, match="segments must be >= 1, got 0"):
        viz.arc_points(1.0, 1.0, 0.3, 1, segments=0)


def test_curvature_sign() -> None:
    values = (2.5, -1e-30, 0.0, -0.0, math.nan, math.inf)
    assert [viz.curvature_sign(v) for v in values] == [1, -1, 0, 0, 0, 0]


def test_the_arc_of_a_model_state_has_the_radius_the_model_reports(equilibria) -> None:
    eq = equilibria.get(10.0, 3)
    x, y = eq.x_m + 50.0, eq.y_m - 20.0
    model = TetherModel(TetherParameters())
    ev = model.evaluate(x, y, 0.0, 0.0, 10.0 + model.params.inherent_resistance_ohm)
    points = viz.arc_points(x, y, ev.alpha_rad, viz.curvature_sign(ev.current_a))
    center = viz.arc_center(x, y, ev.alpha_rad, viz.curvature_sign(ev.current_a))
    for p in points:
        assert abs(math.hypot(p.x_m - center.x_m, p.y_m - center.y_m) - ev.radius_m) <= 1.0e-6
    assert abs(points[-1].x_m - x) <= TOLERANCE_M and abs(points[-1].y_m - y) <= TOLERANCE_M


def test_viewer_throttle_sends_every_state_at_rate_zero_and_at_most_rate_hz_otherwise() -> None:
    every = viz.ViewerThrottle(0.0)
    assert all(every.due(t * 1e-4) for t in range(100))
    throttle = viz.ViewerThrottle(10.0)
    times = [k * 0.03 for k in range(34)]  # 1 s of states every 30 ms
    sent = [t for t in times if throttle.due(t)]
    assert sent == pytest.approx([0.0, 0.12, 0.24, 0.36, 0.48, 0.6, 0.72, 0.84, 0.96])
    assert throttle.due(0.97, force=True) and not throttle.due(1.0)
    assert viz.VIEWER_DEFAULT_RATE_HZ == {"lockstep": 0.0, "realtime": 10.0}
    with pytest.raises(ValueError, match="rate_hz must be finite and >= 0, got -1"):
        viz.ViewerThrottle(-1.0)


def test_standard_messages_carry_the_values_of_the_state() -> None:
    from edt_interfaces.msg import TetherState
    from edt_tether.nodes import standard_messages as sm
    from visualization_msgs.msg import Marker

    state = TetherState(x_m=1154.1, y_m=-3597.7, alpha_rad=0.35, current_a=-0.4)
    state.header.stamp.sec, state.header.stamp.nanosec = 12340, 500_000_000
    position = sm.subsatellite_position(state)
    assert (position.point.x, position.point.y, position.point.z) == (1154.1, -3597.7, 0.0)
    assert position.header.frame_id == "orbital" and position.header.stamp == state.header.stamp
    marker = sm.tether_marker(state, segments=8)
    assert marker.type == Marker.LINE_STRIP and marker.action == Marker.ADD
    assert marker.header.frame_id == "orbital" and marker.header.stamp == state.header.stamp
    assert marker.scale.x == sm.LINE_WIDTH_M and marker.color.a == 1.0 and marker.pose.orientation.w == 1.0
    expected = viz.arc_points(1154.1, -3597.7, 0.35, -1, segments=8)
    assert [(p.x, p.y, p.z) for p in marker.points] == [(p.x_m, p.y_m, 0.0) for p in expected]
    assert (sm.SUBSATELLITE_POSITION_TOPIC, sm.TETHER_MARKER_TOPIC) == ("edt/subsatellite_position",
                                                                        "edt/tether_marker")
