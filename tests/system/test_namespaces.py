"""Names and namespaces (issue 12): relative loop topics and action, defaults by executable.

- ``plant_node --ros-args -r __ns:=/tether_b -r __node:=plant_b`` starts (it used to end in a
  traceback: the defaults were looked up by the runtime name), publishes its state in its
  namespace and keeps its executable's defaults;
- two ``edt launch`` runs in different namespaces of one ROS domain run side by side, each
  equal to its own offline run (the bit-equality of the lockstep test).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from edt_tether.contract import TETHER_STATE_TOPIC, resolve, status_name
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
from edt_tether.tools.launcher import run_launch
from rcl_interfaces.msg import ParameterType
from system_harness import START_TIMEOUT_S, TAG_VARIABLE, wait_until


def test_contract_resolves_relative_names_in_a_namespace() -> None:
    assert resolve(TETHER_STATE_TOPIC, "/tether_b") == "/tether_b/edt/tether_state"
    assert resolve(TETHER_STATE_TOPIC, "tether_b/") == "/tether_b/edt/tether_state"
    assert resolve(TETHER_STATE_TOPIC) == "/edt/tether_state"
    assert resolve("/clock", "/tether_b") == "/clock"
    assert status_name("plant_node", "/tether_b") == "tether_b/plant_node"
    assert status_name("plant_node", "/") == "plant_node"


def test_renamed_plant_in_a_namespace_keeps_its_executables_defaults(ros) -> None:
    probe = ros.probe()
    diagnostics = probe.watch_diagnostics()
    plant = ros.processes.start_node("plant_node", extra=["-r", "__ns:=/tether_b", "-r", "__node:=plant_b"])
    controller = ros.processes.start_node("controller_node", extra=["-r", "__ns:=/tether_b",
                                                                    "-r", "__node:=law_b"])
    wait_until(lambda: {"tether_b/plant_b", "tether_b/law_b"} <= set(diagnostics), START_TIMEOUT_S,
               "the renamed nodes' /diagnostics", ros.processes)
    assert plant.alive() and controller.alive()
    assert "Traceback" not in plant.stderr() + controller.stderr()
    [mode, final] = probe.get_parameters("tether_b/plant_b", ["mode", "duration_s"])
    assert (mode.string_value, final.double_value) == ("lockstep", 60000.0)  # config/plant.yaml
    # use_sim_time comes from config/controller.yaml (true), which a renamed node used to miss
    [sim_time] = probe.get_parameters("tether_b/law_b", ["use_sim_time"])
    assert sim_time.type == ParameterType.PARAMETER_BOOL and sim_time.bool_value is True
    topics = dict(probe.node.get_topic_names_and_types())
    assert "/tether_b/edt/tether_state" in topics and "/tether_b/edt/resistance_command" in topics
    assert "/edt/tether_state" not in topics
    actions = {name for name, _ in probe.node.get_service_names_and_types()}
    assert "/tether_b/maneuver/_action/send_goal" in actions


def test_two_namespaced_launches_share_a_domain_each_equal_to_offline(ros, monkeypatch: pytest.MonkeyPatch
                                                                     ) -> None:
    monkeypatch.setenv(TAG_VARIABLE, ros.tag)
    scenarios = {"/tether_a": Scenario(duration_s=3000.0, maneuver_time_s=2000.0),
                 "/tether_b": Scenario(duration_s=3000.0, maneuver_time_s=2000.0, to_res_u_ohm=30.0)}
    outcomes: dict[str, object] = {}
    errors: list[BaseException] = []

    def run(namespace: str) -> None:
        try:
            outcomes[namespace] = run_launch(scenarios[namespace], domain_id=ros.domain_id, timeout_s=180.0,
                                             log_dir=ros.tmp_path / namespace.strip("/"), namespace=namespace)
        except BaseException as error:  # noqa: BLE001 - re-raised in the test thread
            errors.append(error)

    threads = [threading.Thread(target=run, args=(namespace,)) for namespace in scenarios]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(240.0)
    assert not errors, errors
    for namespace, scenario in scenarios.items():
        outcome, offline = outcomes[namespace], simulate(scenario)
        assert outcome.summary["missing_steps"] == 0, (namespace, outcome.notes, outcome.events)
        assert outcome.result.time_s == offline.time_s
        assert np.array_equal(outcome.result.state_array, offline.state_array), namespace
        assert outcome.result.res_u_applied_ohm == offline.res_u_applied_ohm
    # the two runs differ (different targets): neither observer took the other's samples
    assert outcomes["/tether_a"].summary["final_error_m"] != pytest.approx(
        outcomes["/tether_b"].summary["final_error_m"])
