"""Lockstep over DDS reproduces the offline simulator exactly (issue 3, first system test).

The paper's Fig. 8 maneuver (fl, 10 -> 50 ohm, quadrant 3, 30,000 s + 30,000 s settle,
6,000 periods of 10 s) runs on the three node processes through ``edt launch``'s Python entry
point and, in the test process, through :func:`edt_tether.simulation.simulate` with the same
Scenario. Lockstep runs the same sequence with the same core objects, so every sampled state
must agree to rounding (1e-6 m), and the step count exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from edt_tether.tools.launcher import run_launch
from system_harness import START_TIMEOUT_S, TAG_VARIABLE, start_loop, wait_until

POSITION_TOLERANCE_M = 1.0e-6
VELOCITY_TOLERANCE_M_S = 1.0e-9
#: The controller's and the actuator's join_settle_s (their config defaults): the first round
#: trip waits for both gates.
JOIN_SETTLE_S = 0.2


def test_fig8_lockstep_over_dds_matches_edt_simulate(ros, monkeypatch: pytest.MonkeyPatch) -> None:
    scenario = Scenario()
    assert (scenario.controller, scenario.from_res_u_ohm, scenario.to_res_u_ohm, scenario.quadrant,
            scenario.maneuver_time_s, scenario.duration_s) == ("fl", 10.0, 50.0, 3, 30000.0, 60000.0)
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)  # the launcher's children inherit it: see the finalizer
    outcome = run_launch(scenario, mode="lockstep", domain_id=ros.domain_id, log_dir=ros.tmp_path / "launch",
                         timeout_s=240.0)
    offline = simulate(scenario)

    assert outcome.notes == []
    assert outcome.summary["missing_steps"] == 0
    assert len(outcome.result.time_s) == len(offline.time_s) == 6001
    assert outcome.result.time_s == offline.time_s
    ros_states = outcome.result.state_array
    offline_states = offline.state_array
    position_gap_m = np.abs(ros_states[:, [0, 2]] - offline_states[:, [0, 2]]).max()
    velocity_gap_m_s = np.abs(ros_states[:, [1, 3]] - offline_states[:, [1, 3]]).max()
    assert position_gap_m <= POSITION_TOLERANCE_M
    assert velocity_gap_m_s <= VELOCITY_TOLERANCE_M_S
    assert np.allclose(outcome.result.res_u_applied_ohm, offline.res_u_applied_ohm, rtol=0.0, atol=1e-9)

    ros_summary, offline_summary = outcome.summary, offline.summary()
    assert ros_summary["ok"] and ros_summary["converged"]
    assert ros_summary["steps"] == offline_summary["steps"]
    for key in ("final_error_m", "y_peak_to_peak_after_maneuver_m", "res_total_min_ohm",
                "res_total_max_ohm", "res_u_commanded_min_ohm"):
        assert ros_summary[key] == pytest.approx(offline_summary[key], abs=1e-6), key
    assert ros_summary["infeasible_command_count"] == offline_summary["infeasible_command_count"]
    # Every node stopped on the launcher's SIGINT with status 0 (clean shutdown, no crash).
    assert outcome.node_exit_codes == {"plant_node": 0, "controller_node": 0, "actuator_node": 0}


def test_plant_reports_its_rate_with_and_without_the_first_round_trip(ros) -> None:
    """The plant's final /diagnostics: the rate from state 0 out and the closed-loop rate (steps
    1..N from the actuator state of step 0 in), which the DDS benchmark compares with its relay."""
    steps = 200
    loop = start_loop(ros, Scenario(duration_s=steps * 10.0))
    plant = loop.diagnostics
    wait_until(lambda: plant.get("plant_node", {}).get("phase") == "finished", START_TIMEOUT_S + 30.0,
               "the plant's final /diagnostics", ros.processes)
    values = plant["plant_node"]
    wall_s, loop_wall_s = float(values["wall_time_s"]), float(values["closed_loop_wall_time_s"])
    # /diagnostics and the actuator states are separate topics: on a loaded machine the final
    # status can be taken before the probe has taken the last states (seen: 159 of 201)
    wait_until(lambda: len({m.step for m in loop.actuator_states}) == steps + 1, 10.0,
               f"the {steps + 1} actuator states", ros.processes)
    # the first round trip holds both join gates, so the closed loop is at least that much shorter
    assert 0.0 < loop_wall_s <= wall_s - 2 * JOIN_SETTLE_S
    assert float(values["closed_loop_steps_per_s"]) == pytest.approx(steps / loop_wall_s, rel=1e-12)
    assert float(values["steps_per_s"]) == pytest.approx(steps / wall_s, rel=1e-12)


@pytest.mark.parametrize("values", [
    {"controller": "scheduled", "linear_gain": "designed"},
    {"controller": "hybrid", "linear_gain": "designed"},
], ids=["scheduled", "hybrid-designed"])
def test_controller_laws_in_lockstep_equal_the_offline_run(ros, monkeypatch: pytest.MonkeyPatch,
                                                          values: dict) -> None:
    """The controller node flies ``controller: scheduled`` and ``linear_gain: designed`` as
    simulate() does (issue 12): the same trajectory, bit for bit."""
    scenario = Scenario.from_dict({"duration_s": 20000.0, "maneuver_time_s": 10000.0, **values})
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)
    outcome = run_launch(scenario, domain_id=ros.domain_id, log_dir=ros.tmp_path / "launch", timeout_s=240.0)
    offline = simulate(scenario)
    assert outcome.summary["missing_steps"] == 0
    assert outcome.result.time_s == offline.time_s
    assert np.array_equal(outcome.result.state_array, offline.state_array)
    assert outcome.result.res_u_applied_ohm == offline.res_u_applied_ohm
    assert outcome.summary["hybrid_switch_time_s"] == offline.summary()["hybrid_switch_time_s"]
