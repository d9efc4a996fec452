"""Realtime mode and the /maneuver action (issue 3).

Both run free at a high real-time factor (1,000 sim s per wall s: 100 steps/s at the 10 s
period), so the 11,000 s maneuver takes 11 s of wall time. In realtime the plant integrates with the
newest applied value it has, so the run need not equal the offline one bit for bit; it must
converge to the same target.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from edt_interfaces.action import Maneuver
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from edt_tether.tools.launcher import run_launch
from rclpy.action import ActionClient
from system_harness import START_TIMEOUT_S, TAG_VARIABLE, start_loop, wait_until

#: Wall-clock deadlines every 10 ms: run alone (make test), not beside other tests.
pytestmark = pytest.mark.serial
REAL_TIME_FACTOR = 1000.0
PERIOD_S = 10.0
#: fl, 10 -> 50 ohm in 10,000 s, then 1,000 s: offline |x - x*| = 0.04 m, |y - y*| = 15 m.
MANEUVER = Scenario(maneuver_time_s=10000.0, duration_s=11000.0)


def test_realtime_run_converges_to_the_offline_target(ros, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)
    outcome = run_launch(MANEUVER, mode="realtime", real_time_factor=REAL_TIME_FACTOR,
                         domain_id=ros.domain_id, log_dir=ros.tmp_path / "launch", timeout_s=120.0)
    offline = simulate(MANEUVER)
    summary, expected = outcome.summary, offline.summary()

    assert summary["mode"] == "realtime"
    # A node that falls behind in realtime may skip a state; every step is recorded or reported
    # missing, and the last one (the final state) is in the record.
    assert summary["steps"] + summary["missing_steps"] == expected["steps"] == 1101
    assert outcome.result.time_s[-1] == MANEUVER.duration_s
    assert (summary["target_x_m"], summary["target_y_m"]) == (expected["target_x_m"], expected["target_y_m"])
    assert summary["ok"] and summary["converged"]
    final = outcome.result.state_array[-1]
    assert abs(final[0] - summary["target_x_m"]) <= MANEUVER.convergence_x_tolerance_m
    # The final distance is mostly the phase of the residual y_A oscillation, which late steps
    # under load shift (seen: 17.8 m against 15.3 m offline); it stays within that oscillation.
    assert summary["final_error_m"] <= (expected["y_peak_to_peak_after_maneuver_m"]
                                        + MANEUVER.convergence_x_tolerance_m)
    assert summary["y_peak_to_peak_after_maneuver_m"] <= MANEUVER.convergence_y_bound_m


def test_maneuver_action_goal_round_trip(ros) -> None:
    """Hold at 10 ohm, then a goal to 50 ohm: accepted, feedback, success with the offline numbers."""
    hold = Scenario(to_res_u_ohm=10.0, duration_s=200000.0)
    loop = start_loop(ros, hold, plant={"mode": "realtime", "real_time_factor": REAL_TIME_FACTOR},
                      controller={"goal_settle_time_s": 1000.0, "feedback_every_steps": 20})
    client = ActionClient(loop.probe.node, Maneuver, "/maneuver")
    assert client.wait_for_server(timeout_sec=START_TIMEOUT_S), "no /maneuver action server"
    wait_until(lambda: len(loop.states) >= 20, START_TIMEOUT_S, "the loop running", ros.processes)

    bad = loop.probe.send_goal(client, Maneuver.Goal(
        target_res_u_ohm=50.0, quadrant=7, maneuver_time_s=10000.0, controller="fl"), 10.0, "quadrant 7")
    assert not bad.accepted

    feedback: list[Maneuver.Feedback] = []
    lock = threading.Lock()

    def on_feedback(msg) -> None:
        with lock:
            feedback.append(msg.feedback)

    goal = Maneuver.Goal(target_res_u_ohm=50.0, quadrant=3, maneuver_time_s=10000.0, controller="fl")
    handle = loop.probe.send_goal(client, goal, 10.0, "50 ohm", feedback_callback=on_feedback)
    assert handle.accepted
    goal_step = loop.states[-1].step
    response = loop.probe.wait_future(handle.get_result_async(), 60.0, "the goal's result")
    result = response.result
    # Feedback and result travel on different topics: the last feedback may arrive after the
    # result. It comes every 20 states (10,990 s after the first state if none was skipped).
    last_feedback_s = 11000.0 - 20 * PERIOD_S - PERIOD_S
    wait_until(lambda: bool(feedback) and feedback[-1].sim_time_s >= last_feedback_s, 5.0,
               f"feedback at sim_time_s >= {last_feedback_s:g} s")
    client.destroy()

    assert result.success, result.message
    assert result.message.startswith("reached")
    assert 0.0 <= result.final_error_m <= 1.0
    # The same maneuver offline, from the 10 ohm equilibrium at rest: y excursion within 5 %.
    offline = simulate(MANEUVER)
    assert result.y_peak_to_peak_m == pytest.approx(np.ptp(offline.state_array[:, 2]), rel=0.05)

    with lock:
        progress = [f.progress for f in feedback]
        sim_times = [f.sim_time_s for f in feedback]
    assert len(progress) >= 40  # 1,100 states of the goal, feedback every 20
    assert all(0.0 <= p <= 1.0 for p in progress)
    assert progress == sorted(progress) and progress[-1] == 1.0
    # The goal's clock starts at its first state: feedback every 20 states is at 190 s, 390 s, ...
    # (later if a state was skipped), not at the law's old start time. Feedback is sent before the
    # end check, so after a skipped state the last one is the final state's (seen in CI: 11,000 s).
    assert 190.0 <= sim_times[0] <= 390.0
    assert sim_times == sorted(sim_times) and last_feedback_s <= sim_times[-1] <= MANEUVER.duration_s
    assert all(math.isfinite(f.x_error_m) and math.isfinite(f.y_error_m) for f in feedback)
    assert loop.states[-1].step > goal_step
