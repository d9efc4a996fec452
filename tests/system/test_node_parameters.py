"""Invalid parameter values are rejected with a reason naming the parameter (issue 3).

At start-up: the node exits with status 2 and prints one line naming the parameter and what
is allowed. At run time: ``/<node>/set_parameters`` (called from an rclpy client in the test
process) answers ``successful=False`` with such a reason, and the old value stays in force.
"""

from __future__ import annotations

import pytest
from edt_tether.scenario import Scenario
from rcl_interfaces.msg import ParameterType
from system_harness import START_TIMEOUT_S, start_loop, wait_until

EXIT_CONFIG = 2


@pytest.mark.parametrize(("node", "argument", "expected"), [
    ("plant_node", "real_time_factor:=0.0", ("real_time_factor", "[0.001, 1e+06]")),
    ("plant_node", "quadrant:=5", ("quadrant", "[3, 4]")),
    ("controller_node", "controller:=pid", ("controller", "'linear', 'fl', 'hybrid'")),
    ("controller_node", "to_res_u_ohm:=99999.0", ("to_res_u_ohm", "quadrant 3")),
    # a string for a number: refused naming the key (it was silently ignored, rcl kept the default)
    ("controller_node", "to_res_u_ohm:=fifty", ("to_res_u_ohm", "of type float")),
    ("actuator_node", "potentiometer.max_ohm:=0.0", ("potentiometer.max_ohm", "[0.001, 1e+06]")),
])
def test_invalid_value_at_start_up_exits_2_with_one_line(ros, node: str, argument: str,
                                                         expected: tuple[str, str]) -> None:
    process = ros.processes.start_node(node, extra=["-p", argument])
    assert process.popen.wait(START_TIMEOUT_S) == EXIT_CONFIG
    lines = [line for line in process.stderr().splitlines() if line.strip()]
    assert len(lines) == 1, lines
    for text in expected:
        assert text in lines[0]


def _value(message) -> float | str:
    return {ParameterType.PARAMETER_DOUBLE: message.double_value,
            ParameterType.PARAMETER_STRING: message.string_value}[message.type]


def test_out_of_range_set_parameters_is_refused_with_a_reason(ros) -> None:
    # The loop is up but idle: the plant waits for an observer that never comes.
    loop = start_loop(ros, Scenario())
    probe = loop.probe
    refusals = [
        ("controller_node", "to_res_u_ohm", -5.0, ("to_res_u_ohm", "Min: 0.0, Max: 100000.0")),
        ("controller_node", "controller", "pid", ("controller", "'hybrid'")),
        ("controller_node", "to_res_u_ohm", 99999.0, ("to_res_u_ohm", "quadrant 3")),
        ("plant_node", "real_time_factor", 0.0, ("real_time_factor", "Min: 0.001")),
        ("plant_node", "duration_s", 10.0, ("duration_s", "read-only")),
        ("actuator_node", "potentiometer.rate_limit_ohm_s", -1.0, ("potentiometer.rate_limit_ohm_s", "Min:")),
        ("actuator_node", "potentiometer.min_ohm", 2000.0, ("min_ohm", "max_ohm")),
    ]
    for node in loop.nodes:
        service = f"/{node.name}/set_parameters"
        wait_until(lambda s=service: s in dict(probe.node.get_service_names_and_types()),
                   START_TIMEOUT_S, service, ros.processes)
    before = {(node, name): _value(probe.get_parameters(node, [name])[0]) for node, name, _, _ in refusals}
    for node, name, value, expected in refusals:
        [result] = probe.set_parameters(node, {name: value})
        assert not result.successful, (node, name, value)
        for text in expected:
            assert text in result.reason, (node, name, result.reason)
    after = {(node, name): _value(probe.get_parameters(node, [name])[0]) for node, name, _, _ in refusals}
    assert after == before
    assert before[("controller_node", "to_res_u_ohm")] == 50.0

    # A valid value of the same parameter is taken: the refusals above were about the values.
    [result] = probe.set_parameters("controller_node", {"to_res_u_ohm": 40.0})
    assert result.successful, result.reason
    [value] = probe.get_parameters("controller_node", ["to_res_u_ohm"])
    assert value.double_value == 40.0
