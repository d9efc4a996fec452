"""Bad input at the nodes' own entry points, table-driven (issue 14): a ``--params-file``, and
Maneuver action goals. Each refusal: exit 2 with one line naming the key (start-up), or a
rejected goal with nothing applied (the controller's parameters unchanged); never a traceback.
(``-p`` and ``set_parameters`` have their table in test_node_parameters.py, the launcher's in
test_launch_bad_inputs.py.)
"""

from __future__ import annotations

import math

import pytest
import yaml
from edt_interfaces.action import Maneuver
from rclpy.action import ActionClient
from system_harness import START_TIMEOUT_S, wait_until

EXIT_CONFIG = 2

PARAMS_FILE = [
    ("plant_node", {"quadrant": 5}, ["quadrant"]),
    ("plant_node", {"run_plan": "/nonexistent/run_plan.json"}, ["run_plan", "not a run plan"]),
    ("plant_node", {"viewer_max_rate_hz": -5.0}, ["viewer_max_rate_hz"]),
    ("controller_node", {"to_res_u_ohm": "fifty"}, ["to_res_u_ohm"]),
    ("controller_node", {"linear_gain": "lqr"}, ["linear_gain", "'poles', 'designed'"]),
    ("controller_node", {"controller": "scheduled", "to_quadrant": 4},
     ["scheduled", "one quadrant"]),
    ("actuator_node", {"potentiometer": {"min_ohm": 2000.0}}, ["min_ohm"]),
]


@pytest.mark.parametrize(("node", "values", "words"), PARAMS_FILE,
                         ids=[f"{node}-{next(iter(values))}" for node, values, _ in PARAMS_FILE])
def test_a_bad_params_file_value_exits_2_with_one_line(ros, node: str, values: dict, words: list) -> None:
    path = ros.tmp_path / "bad.params.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}), encoding="utf-8")
    process = ros.processes.start_node(node, path)
    assert process.popen.wait(START_TIMEOUT_S) == EXIT_CONFIG
    lines = [line for line in process.stderr().splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in process.stderr(), lines
    for text in words:
        assert text in lines[0], (text, lines[0])


GOALS = [
    ({"target_res_u_ohm": math.nan}, "NaN target"),
    ({"target_res_u_ohm": -1.0}, "negative target"),
    ({"target_res_u_ohm": 1.0e9}, "target beyond 1e5 ohm"),
    ({"quadrant": 7}, "quadrant 7"),
    ({"controller": "pid"}, "unknown law"),
    ({"maneuver_time_s": 0.0}, "zero maneuver time"),
    ({"maneuver_time_s": math.inf}, "infinite maneuver time"),
]


def test_bad_maneuver_goals_are_rejected_and_change_nothing(ros) -> None:
    controller = ros.processes.start_node("controller_node")
    probe = ros.probe()
    client = ActionClient(probe.node, Maneuver, "/maneuver")
    assert client.wait_for_server(timeout_sec=START_TIMEOUT_S), "no /maneuver action server"
    names = ["to_res_u_ohm", "maneuver_time_s", "controller", "to_quadrant"]
    wait_until(lambda: probe.get_parameters("controller_node", names), START_TIMEOUT_S, "the parameters")
    before = [str(v) for v in probe.get_parameters("controller_node", names)]
    for fields, what in GOALS:
        goal = Maneuver.Goal(target_res_u_ohm=30.0, quadrant=0, maneuver_time_s=10000.0, controller="fl")
        for name, value in fields.items():
            setattr(goal, name, value)
        response = probe.send_goal(client, goal, 10.0, what)
        assert not response.accepted, what
    assert [str(v) for v in probe.get_parameters("controller_node", names)] == before
    assert controller.alive() and "Traceback" not in controller.stderr()
    assert controller.stderr().count("Maneuver goal rejected") == len(GOALS)
