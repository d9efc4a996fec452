"""Standard messages beside the project's own, so that RViz, Foxglove and PlotJuggler draw the tether.

From one ``edt_interfaces/msg/TetherState`` (its stamp, x_m, y_m, alpha_rad, current_a):

===============================  ==================================  ================================
topic (relative)                 type                                content
===============================  ==================================  ================================
``edt/subsatellite_position``    ``geometry_msgs/msg/PointStamped``  A at (x_m, y_m, 0) m
``edt/tether_marker``            ``visualization_msgs/msg/Marker``   LINE_STRIP from B (origin) to A
===============================  ==================================  ================================

Both in the frame ``orbital`` (B at the origin, x along e_r, y along e_theta, metres), stamped
with the state's (sim-time) stamp; the arc's points come from :func:`edt_tether.viz.arc_points`.

QoS (:data:`VIEWER_QOS`): reliable, volatile, keep-last :data:`~edt_tether.contract.LOOP_WRITER_DEPTH`
(1000). Reliable so that every subscriber's default (RViz's displays, ``ros2 topic echo``,
foxglove_bridge) matches; volatile because a viewer wants the newest state, not a replay;
keep-last, so a slow viewer never holds back the writer. The depth is the loop writers': a reader
that stalls for fewer than 1000 states (a recorder's fsync on a loaded disk, a process short of
CPU) gets the missed states resent from the writer's history, as on the loop topics, so an
``edt launch --record`` recording holds the view of every lockstep state (keep-last 10 lost
them; the measurements are in docs/ros.md, "QoS, per topic, with the reason"). The plant
publishes them as its own thread of output; they never feed the loop.

How the plant uses this module (``nodes/plant_node.py``): once per published
TetherState ``msg``, ``if throttle.due(time.monotonic(), force=first_or_last_step):
publisher.publish(...)`` with :func:`subsatellite_position` and :func:`tether_marker`, where
``throttle = edt_tether.viz.ViewerThrottle(rate)`` and ``rate`` a plant parameter
(``viewer_max_rate_hz``, Hz, 0 = every state; default
:data:`edt_tether.viz.VIEWER_DEFAULT_RATE_HZ` of the mode: every state in lockstep, 10 Hz of
wall time in realtime). It publishes them only while somebody reads them (checked every 0.1 s
of wall time), so a run without viewers pays nothing for them.
"""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker

from edt_tether.contract import (  # noqa: F401 - the topic names are re-exported
    LOOP_WRITER_DEPTH,
    SUBSATELLITE_POSITION_TOPIC,
    TETHER_MARKER_TOPIC,
)
from edt_tether.viz import ARC_SEGMENTS, ORBITAL_FRAME, arc_points, curvature_sign

VIEWER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=LOOP_WRITER_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: Marker namespace and id: one marker, replaced by every new state.
MARKER_NAMESPACE = "edt_tether"
MARKER_ID = 0
#: Drawn width of the tether (m): visible at the scale of the 5 km tether.
LINE_WIDTH_M = 20.0
#: Colour of the tether (RGBA in [0, 1]; alpha 1: a Marker with alpha 0 is invisible).
LINE_COLOR = (1.0, 0.55, 0.0, 1.0)


def _header(state: Any) -> Header:
    stamp = state.header.stamp  # a rosidl Time or a protocol.cdr record of one
    return Header(stamp=Time(sec=stamp.sec, nanosec=stamp.nanosec), frame_id=ORBITAL_FRAME)


def subsatellite_position(state: Any) -> PointStamped:
    """A's position of the TetherState ``state`` as a PointStamped in the orbital frame (m)."""
    return PointStamped(header=_header(state), point=Point(x=state.x_m, y=state.y_m, z=0.0))


def tether_marker(state: Any, segments: int = ARC_SEGMENTS, line_width_m: float = LINE_WIDTH_M) -> Marker:
    """The tether arc of the TetherState ``state`` as a LINE_STRIP Marker (orbital frame, m).

    Raises ValueError (:func:`edt_tether.viz.arc_points`) for a state with a non-finite position
    or alpha outside [0, pi): such a state is not drawn.
    """
    points = arc_points(state.x_m, state.y_m, state.alpha_rad, curvature_sign(state.current_a), segments)
    marker = Marker(header=_header(state), ns=MARKER_NAMESPACE, id=MARKER_ID, type=Marker.LINE_STRIP,
                    action=Marker.ADD, frame_locked=False,
                    points=[Point(x=p.x_m, y=p.y_m, z=0.0) for p in points],
                    color=ColorRGBA(r=LINE_COLOR[0], g=LINE_COLOR[1], b=LINE_COLOR[2], a=LINE_COLOR[3]))
    marker.pose.orientation.w = 1.0
    marker.scale.x = line_width_m
    return marker
