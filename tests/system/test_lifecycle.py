"""The three nodes are managed (lifecycle) nodes (issue 12).

- started with ``autostart: false`` a node waits unconfigured and the plant publishes nothing
  until a manager configures and activates it through the standard lifecycle services;
- a configure refusal is FAILURE with the reason (naming the parameter) on /diagnostics, and
  the node stays unconfigured;
- deactivating the plant mid-run pauses the loop (no new state), activating it resumes it, and
  the trajectory is still the offline one;
- observers that come and go never alter the loop: a lockstep run with an extra recorder, and
  one with a volatile ``echo``-like reader attached, give the trajectory of the run without.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from edt_interfaces.msg import TetherState
from edt_tether.contract import TETHER_STATE_TOPIC
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from edt_tether.tools import launcher
from edt_tether.tools.launcher import run_launch
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.qos import QoSProfile
from system_harness import (
    START_TIMEOUT_S,
    TAG_VARIABLE,
    bring_up,
    wait_for_step,
    wait_until,
    write_params_files,
)

SHORT = Scenario(duration_s=3000.0, maneuver_time_s=2000.0)
CONFIGURE, ACTIVATE, DEACTIVATE = 1, 3, 4
#: The probe reads only the states: the plant's writer has one observer, the others none.
STATE_ONLY = {"plant_node": 1}


def _state(probe, node: str) -> str:
    return probe.call(GetState, f"/{node}/get_state", GetState.Request()).current_state.label


def _change(probe, node: str, transition: int) -> bool:
    request = ChangeState.Request()
    request.transition.id = transition
    return probe.call(ChangeState, f"/{node}/change_state", request).success


def _managed_nodes(ros, scenario: Scenario) -> tuple:
    """The three nodes started with ``autostart: false`` for ``scenario``, and a probe recording
    the states and /diagnostics: ``(probe, states, diagnostics)``."""
    probe = ros.probe()
    states = probe.record(TETHER_STATE_TOPIC, TetherState)
    diagnostics = probe.watch_diagnostics()
    params = write_params_files(ros.tmp_path, scenario)
    for name in launcher.NODE_NAMES:
        ros.processes.start_node(name, params[name], launcher.MANAGED_ARGS)
    return probe, states, diagnostics


def test_managed_nodes_wait_unconfigured_then_run_when_activated(ros) -> None:
    probe, states, diagnostics = _managed_nodes(ros, SHORT)
    wait_until(lambda: set(launcher.NODE_NAMES) <= set(diagnostics), START_TIMEOUT_S,
               "the nodes' /diagnostics", ros.processes)
    time.sleep(1.0)
    assert {name: _state(probe, name) for name in launcher.NODE_NAMES} == dict.fromkeys(
        launcher.NODE_NAMES, "unconfigured")
    assert diagnostics["plant_node"]["lifecycle"] == "unconfigured"
    assert states == []
    bring_up(probe, diagnostics, ros.processes, observers=STATE_ONLY)
    assert {name: _state(probe, name) for name in launcher.NODE_NAMES} == dict.fromkeys(
        launcher.NODE_NAMES, "active")
    wait_until(lambda: diagnostics.get("plant_node", {}).get("phase") == "finished", START_TIMEOUT_S,
               "the end of the run", ros.processes)
    wait_for_step(states, 300, "the probe's state 300", ros.processes)
    offline = simulate(SHORT)
    ordered = sorted(states, key=lambda m: m.step)
    ros_states = np.array([(m.x_m, m.x_dot_m_s, m.y_m, m.y_dot_m_s) for m in ordered])
    assert np.array_equal(ros_states, offline.state_array)


def test_configure_refusal_names_the_parameter_and_stays_unconfigured(ros) -> None:
    probe = ros.probe()
    diagnostics = probe.watch_diagnostics()
    ros.processes.start_node("controller_node", extra=[*launcher.MANAGED_ARGS, "-p", "to_res_u_ohm:=99999.0"])
    wait_until(lambda: "controller_node" in diagnostics, START_TIMEOUT_S, "the controller's /diagnostics",
               ros.processes)
    assert not _change(probe, "controller_node", CONFIGURE)
    assert _state(probe, "controller_node") == "unconfigured"
    wait_until(lambda: diagnostics["controller_node"]["level"] == str(int.from_bytes(DiagnosticStatus.ERROR)),
               10.0, "the refusal on /diagnostics", ros.processes)
    assert "to_res_u_ohm = 99999 ohm has no relative equilibrium" in diagnostics["controller_node"]["message"]
    assert "Traceback" not in ros.processes.started[0].stderr()


def test_a_transition_the_state_lacks_is_refused_and_the_node_lives_on(ros) -> None:
    # rclpy alone raises out of the executor here: `ros2 lifecycle set` twice killed the node
    probe = ros.probe()
    diagnostics = probe.watch_diagnostics()
    ros.processes.start_node("actuator_node", extra=list(launcher.MANAGED_ARGS))
    wait_until(lambda: "actuator_node" in diagnostics, START_TIMEOUT_S, "the actuator's /diagnostics",
               ros.processes)
    assert not _change(probe, "actuator_node", ACTIVATE)  # unconfigured has no activate
    assert _state(probe, "actuator_node") == "unconfigured"
    assert _change(probe, "actuator_node", CONFIGURE)
    assert not _change(probe, "actuator_node", CONFIGURE)  # inactive has no configure
    assert _state(probe, "actuator_node") == "inactive"
    wait_until(lambda: diagnostics["actuator_node"].get("refused_transitions") == "2", 10.0,
               "refused_transitions = 2 on /diagnostics", ros.processes)
    process = ros.processes.started[0]
    assert process.alive()
    refused = "refused: not available in state 'unconfigured' (available: configure, shutdown)"
    assert refused in process.stderr()
    assert "Traceback" not in process.stderr()


def test_deactivated_plant_pauses_and_resumes_on_the_offline_trajectory(ros) -> None:
    scenario = Scenario(duration_s=20000.0, maneuver_time_s=10000.0)
    probe, states, diagnostics = _managed_nodes(ros, scenario)
    bring_up(probe, diagnostics, ros.processes, observers=STATE_ONLY)
    wait_until(lambda: len(states) >= 50, START_TIMEOUT_S, "50 states", ros.processes)
    assert _change(probe, "plant_node", DEACTIVATE)
    wait_until(lambda: diagnostics["plant_node"]["phase"] in ("paused", "finished"), 10.0, "the pause")
    paused_at = len(states)
    time.sleep(1.0)
    assert len(states) <= paused_at + 1  # at most the state of the answer already in flight
    assert 0 < len(states) < 2001, "the run ended before the pause: make it longer"
    assert _change(probe, "plant_node", ACTIVATE)
    wait_until(lambda: diagnostics.get("plant_node", {}).get("phase") == "finished", START_TIMEOUT_S,
               "the end of the resumed run", ros.processes)
    wait_for_step(states, 2000, "the probe's state 2000", ros.processes)
    offline = simulate(scenario)
    by_step = {m.step: (m.x_m, m.x_dot_m_s, m.y_m, m.y_dot_m_s) for m in states}
    assert sorted(by_step) == list(range(2001))
    assert np.array_equal(np.array([by_step[k] for k in range(2001)]), offline.state_array)


@pytest.mark.parametrize("extra", ["recorder", "echo"])
def test_an_extra_observer_does_not_alter_the_lockstep_run(ros, monkeypatch: pytest.MonkeyPatch, extra: str
                                                          ) -> None:
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)
    plain = run_launch(SHORT, domain_id=ros.domain_id, log_dir=ros.tmp_path / "plain", timeout_s=120.0)
    echoed: list = []
    if extra == "echo":  # a volatile reader, as `ros2 topic echo` makes, on the state topic
        probe = ros.probe()
        probe.node.create_subscription(TetherState, TETHER_STATE_TOPIC, echoed.append, QoSProfile(depth=10))
        outcome = run_launch(SHORT, domain_id=ros.domain_id, log_dir=ros.tmp_path / "echo", timeout_s=120.0)
        assert echoed, "the echo reader received nothing"
    else:
        outcome = run_launch(SHORT, domain_id=ros.domain_id, log_dir=ros.tmp_path / "rec", timeout_s=120.0,
                             record_path=ros.tmp_path / "run.mcap")
        assert (ros.tmp_path / "run.mcap").stat().st_size > 0
    assert plain.summary["missing_steps"] == outcome.summary["missing_steps"] == 0
    # process start to the first control step: after the first command, before the run's end
    assert 0.0 < plain.summary["startup_s"] < plain.result.wall_time_s + plain.summary["startup_s"]
    assert plain.summary["startup_s"] is not None and outcome.summary["startup_s"] > 0.0
    assert len(outcome.result.time_s) == 301
    assert np.array_equal(outcome.result.state_array, plain.result.state_array)
    assert outcome.result.res_u_applied_ohm == plain.result.res_u_applied_ohm


def test_plant_takes_its_start_from_the_run_plan_and_refuses_another_runs(ros, tmp_path) -> None:
    """The run plan is used, not solved again: a plan whose start equilibrium is moved by 1 m
    moves the plant's state 0 by 1 m; a plan made for another Res_u is refused at configure."""
    import json

    from edt_tether.plan import write_plan
    from edt_tether.scenario import build
    from system_harness import stand_in_for_plant_peers

    setup = build(SHORT)
    path = write_plan(setup, tmp_path / "plan.json")
    document = json.loads(path.read_text(encoding="utf-8"))
    document["start"]["x_m"] += 1.0
    path.write_text(json.dumps(document), encoding="utf-8")
    probe = ros.probe()
    states, _actuator = stand_in_for_plant_peers(probe)
    ros.processes.start_node("plant_node", extra=["-p", f"run_plan:={path}"])
    wait_until(lambda: states, START_TIMEOUT_S, "state 0", ros.processes)
    assert states[0].step == 0 and states[0].x_m == setup.start.x_m + 1.0
    assert states[0].y_m == setup.start.y_m
    other = ros.processes.start_node("plant_node", extra=["-r", "__node:=plant_other", "-p",
                                                         f"run_plan:={path}", "-p", "from_res_u_ohm:=12.0"])
    assert other.popen.wait(START_TIMEOUT_S) == 2
    lines = [line for line in other.stderr().splitlines() if line.strip()]
    assert len(lines) == 1 and "was made for from_res_u_ohm = 10.0, the node has 12.0" in lines[0], lines
