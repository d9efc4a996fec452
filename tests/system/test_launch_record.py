"""`edt launch --record`: the run's loop topics in an MCAP file that rosbags reads back whole."""

from __future__ import annotations

import pytest
from edt_tether.scenario import Scenario
from edt_tether.tools.launcher import run_launch
from system_harness import TAG_VARIABLE
from test_recording import read_with_rosbags

#: 2,000 s of the Fig. 8 start: 201 lockstep steps.
SCENARIO = Scenario(maneuver_time_s=30000.0, duration_s=2000.0)


def test_launch_record_holds_every_step_as_observed(ros, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)  # the launcher's children inherit it
    path = ros.tmp_path / "run.mcap"
    outcome = run_launch(SCENARIO, mode="lockstep", domain_id=ros.domain_id, log_dir=ros.tmp_path / "launch",
                         record_path=path)
    assert outcome.summary["steps"] == 201 and outcome.summary["missing_steps"] == 0
    messages, _connections, _typestore = read_with_rosbags(path)
    states = messages["/edt/tether_state"]
    applied = messages["/edt/actuator_state"]
    assert [m.step for m in states] == list(range(201))
    assert [m.step for m in applied] == list(range(201))
    assert len(messages["/edt/resistance_command"]) == 201
    # the recorded states are the ones the launcher observed, to the bit
    observed = outcome.result.state_array
    assert [(m.x_m, m.x_dot_m_s, m.y_m, m.y_dot_m_s) for m in states] == [tuple(row) for row in observed]
    assert [m.res_u_applied_ohm for m in applied] == outcome.result.res_u_applied_ohm
    assert "/clock" in messages and "/diagnostics" in messages


def test_launch_record_holds_the_viewer_messages_of_every_state(ros, monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 13: the plant's PointStamped and LINE_STRIP Marker (frame ``orbital``) are in the
    recording by default, one per state in lockstep, each equal to the TetherState of its step."""
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)
    path = ros.tmp_path / "views.mcap"
    outcome = run_launch(SCENARIO, domain_id=ros.domain_id, log_dir=ros.tmp_path / "launch", record_path=path,
                         namespace="/tether_v")
    assert outcome.summary["missing_steps"] == 0
    messages, _connections, _typestore = read_with_rosbags(path)
    states = {_stamp_ns(m): m for m in messages["/tether_v/edt/tether_state"]}
    points = messages["/tether_v/edt/subsatellite_position"]
    markers = messages["/tether_v/edt/tether_marker"]
    assert len(points) == len(markers) == len(states) == 201
    for point, marker in zip(points, markers, strict=True):
        state = states[_stamp_ns(point)]
        assert _stamp_ns(marker) == _stamp_ns(point)
        assert point.header.frame_id == marker.header.frame_id == "orbital"
        assert (point.point.x, point.point.y, point.point.z) == (state.x_m, state.y_m, 0.0)
        assert marker.type == 4 and marker.action == 0  # LINE_STRIP, ADD
        assert (marker.points[0].x, marker.points[0].y) == (0.0, 0.0)  # B at the origin
        assert marker.points[-1].x == pytest.approx(state.x_m, abs=1e-6)
        assert marker.points[-1].y == pytest.approx(state.y_m, abs=1e-6)


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
