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
