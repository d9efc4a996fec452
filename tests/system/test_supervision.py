"""`edt launch` supervision: a controller killed mid-maneuver and respawned still completes
Fig. 8; the stop policy, the respawn limit and a dead plant end the run with exit 3."""

from __future__ import annotations

from pathlib import Path

import pytest
from edt_tether.scenario import Scenario
from edt_tether.tools.faults import KillFault, LaunchPlan
from edt_tether.tools.launcher import EXIT_NODE_DIED, LaunchError, run_launch
from system_harness import TAG_VARIABLE
from test_recording import read_with_rosbags

REPO = Path(__file__).resolve().parents[2]
KILL_AT_S = 10000.0
LOCKSTEP_TIMEOUT_S = 0.5


def _launch(ros, monkeypatch: pytest.MonkeyPatch, scenario: Scenario, plan: LaunchPlan, **kwargs):
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)  # the launcher's children (and respawns) inherit it
    return run_launch(scenario, mode="lockstep", domain_id=ros.domain_id, log_dir=ros.tmp_path / "launch",
                      plan=plan, **kwargs)


# serial: the kill goes out when the launcher's observer sees t = 10,000 s, and the lockstep loop
# does not wait for the observer. With three xdist workers the launcher once starved so long
# that the kill came after the last step (no gap; a fresh clone's ./.ci/run, 2026-12-20).
@pytest.mark.serial
def test_controller_killed_at_10000_s_and_respawned_completes_fig8(ros, monkeypatch) -> None:
    plan = LaunchPlan(on_node_exit="respawn", kills=(KillFault("controller_node", KILL_AT_S),),
                      parameters={"plant_node": {"lockstep_timeout_s": LOCKSTEP_TIMEOUT_S}})
    path = ros.tmp_path / "restart.mcap"
    outcome = _launch(ros, monkeypatch, Scenario(), plan, record_path=path)
    summary = outcome.summary
    # the maneuver still converges: |x - x*| <= 1 m at the end, |y - y*| <= 1000 m after 30,000 s
    assert summary["converged"], summary
    assert summary["steps"] == 6001
    events = outcome.events
    assert any("killed controller_node" in e and "SIGKILL" in e for e in events), events
    assert any("controller_node exited with signal 9 (SIGKILL) (killed as scheduled for t = 10000 s); "
               "respawned (1 of 3" in e for e in events), events

    # the gap in the recording: a run of steps after 10,000 s with no command, each of which
    # the plant left after its lockstep timeout (wall gap between the commands around it)
    messages, _connections, _typestore = read_with_rosbags(path)
    commands = messages["/edt/resistance_command"]
    command_steps = sorted({m.step for m in commands})
    state_steps = [m.step for m in messages["/edt/tether_state"]]
    assert state_steps == list(range(6001))
    missing = sorted(set(range(6001)) - set(command_steps))
    assert missing, "no step without a command: the kill left no gap"
    # the kill goes out when the launcher's observer has taken the state of step 1000; the loop
    # runs ahead of the observer by its backlog, a few steps on a quiet machine and ~200 under
    # a loaded one (seen: the gap began at step 1200 with the other test worker busy; at 1721
    # once the nodes sent CDR bytes and the observer still converted every sample, 1002-1010
    # beside test_lockstep.py since the observer decodes the bytes too)
    assert 1000 <= missing[0] <= 1500
    assert missing == list(range(missing[0], missing[-1] + 1)), "the gap is not one stretch"
    # the launcher's observer and its recorder are two readers: the command the controller wrote
    # just before its SIGKILL can reach one and not the other (a dead writer resends nothing;
    # seen 2026-12-20: the observer lacked step 1013, which the recording has)
    assert summary["missing_steps"] - len(missing) in (0, 1), (summary["missing_steps"], missing)
    # each missing step cost the plant one lockstep timeout, except perhaps the first: a command
    # the controller wrote just before its SIGKILL can reach the actuator (which answers it) and
    # not the launcher's reader (seen once in ~20 runs: 3 timeouts for 4 missing steps)
    plant = [kv for m in messages["/diagnostics"] for s in m.status if s.name == "plant_node"
             for kv in s.values]
    timeouts = max(int(kv.value) for kv in plant if kv.key == "lockstep_timeouts")
    assert timeouts >= len(missing) - 1
    # the respawned controller answered the newest state only, not the history it received
    first_after = next(m for m in commands if m.step > missing[-1])
    assert first_after.step == missing[-1] + 1
    replayed = [m.step for m in commands if m.step < missing[0]]
    assert replayed == sorted(replayed) and len(replayed) == len(set(replayed)), "old states answered again"
    # the result shows the gap as NaN commands, and the plant's held resistance there
    index = outcome.result.time_s.index(missing[0] * 10.0)
    assert outcome.result.res_u_commanded_ohm[index] != outcome.result.res_u_commanded_ohm[index]  # NaN
    held = outcome.result.res_u_applied_ohm[index - 1]
    assert all(r == held for r in outcome.result.res_u_applied_ohm[index:index + len(missing)])


@pytest.mark.parametrize(("plan", "words"), [
    (LaunchPlan(kills=(KillFault("actuator_node", 500.0),)),
     "actuator_node exited early with signal 9 (SIGKILL) (killed as scheduled for t = 500 s) "
     "[on_node_exit: stop]"),
    (LaunchPlan(on_node_exit="respawn", max_respawns=0,
                kills=(KillFault("controller_node", 500.0, "SIGTERM"),)),
     "controller_node exited early with status 0 (killed as scheduled for t = 500 s) "
     "[respawn limit reached]"),
    (LaunchPlan(on_node_exit="respawn", kills=(KillFault("plant_node", 500.0),)),
     "plant_node exited early with signal 9 (SIGKILL) (killed as scheduled for t = 500 s) "
     "[the plant is never respawned]"),
], ids=["stop", "respawn-limit", "plant"])
def test_a_node_exit_that_is_not_respawned_ends_the_run_with_exit_3(ros, monkeypatch, plan, words) -> None:
    with pytest.raises(LaunchError) as error:
        _launch(ros, monkeypatch, Scenario(duration_s=20000.0), plan)
    assert error.value.exit_code == EXIT_NODE_DIED
    assert words in str(error.value)


def test_stuck_actuator_grows_the_error_and_ends_the_run_with_the_controllers_error(ros, monkeypatch) -> None:
    from edt_tether.tools.launcher import load_launch_file

    scenario, plan = load_launch_file(REPO / "launch_scripts" / "fig8_stuck_actuator.yaml")
    outcome = _launch(ros, monkeypatch, scenario, plan)
    summary = outcome.summary
    assert not summary["ok"] and outcome.exit_code == 1
    assert summary["failure"].startswith("actuator not following"), summary["failure"]
    # no process crashed: every node (and the injector) stopped on the launcher's SIGINT with 0
    assert set(outcome.node_exit_codes.values()) == {0}, outcome.node_exit_codes
    result = outcome.result
    applied = result.res_u_applied_ohm
    frozen = applied[1000]
    assert all(value == frozen for value in applied[1000:]), "the resistance moved while stuck"
    x_error = [abs(state[0] - x_ref) for state, x_ref in zip(result.states, result.x_ref_m, strict=True)]
    assert max(x_error[:1000]) < 1.0  # tracked to the metre before
    # and the error grew after (the last steps may have no command, NaN reference, when the
    # launcher stops the nodes: the loop runs on between the ERROR and the stop)
    assert max(e for e in x_error[1000:] if e == e) > 100.0 * max(x_error[:1000])
    # the mismatch held for at least actuator_mismatch_time_s (300 s = 30 steps) before the ERROR
    assert len(result.time_s) >= 1000 + 30
