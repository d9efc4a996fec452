"""`edt inject` between a probe's publisher and a probe's recorder (issue 5, fault injection).

The expected outputs are computed here from the injector's documented rules, with the
documented generators (``random.Random(seed)`` for the drops, one draw per received message;
``random.Random(seed + 1)`` for the Gaussian noise, one draw per noisy field), not taken
from the injector:

- drop 30 % of 400 commands, seed 7: exactly the steps whose draw is >= 0.3 arrive, unchanged;
- noise (sigma 10 m) on x_m and bias (-5 m) on y_m of 400 states: each value is the expected
  one to the bit, and the sample mean / standard deviation of the noise are within bounds;
- freeze from step 5 on the actuator state (a stuck potentiometer): steps 5.. carry step 4's
  applied resistance with their own step and stamp; unfreezing and re-freezing takes a new snapshot;
- sim-time delay: held while /clock < arrival + delay_s, released in order once it is reached;
- bad values are refused naming the parameter (at start-up exit 2, at run time the reason);
- in the realtime loop, 10 % of the controller's commands dropped: exactly the seeded ones are
  missing at the actuator (no other is lost), the plant counts them as late steps, and the
  maneuver converges.
"""

from __future__ import annotations

import math
import random
import statistics
import sys
import time
from collections.abc import Sequence

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
from edt_tether.nodes.common import (
    ACTUATOR_STATE_TOPIC,
    CLOCK_QOS,
    CLOCK_TOPIC,
    DIAGNOSTICS_QOS,
    DIAGNOSTICS_TOPIC,
    OBSERVER_QOS,
    RESISTANCE_COMMAND_TOPIC,
    TETHER_STATE_TOPIC,
    to_stamp,
)
from edt_tether.scenario import Scenario, build
from rosgraph_msgs.msg import Clock
from system_harness import (
    START_TIMEOUT_S,
    RosProbe,
    RosTestBed,
    wait_for_step,
    wait_until,
    write_params_files,
)

INJECTOR = "inject_node"
IN_TOPIC = "/test/inject_in"
OUT_TOPIC = "/test/inject_out"
PERIOD_S = 10.0
REAL_TIME_FACTOR = 1000.0
EXIT_CONFIG = 2
WAIT_S = 30.0
#: How long the injector must hold messages while a reader is missing (s, wall).
HELD_FOR_S = 1.0


def start_injector(bed: RosTestBed, *parameters: str):
    """``edt inject`` between IN_TOPIC and OUT_TOPIC with ``-p`` ``parameters`` (name:=value)."""
    args = ["-p", f"input_topic:={IN_TOPIC}", "-p", f"output_topic:={OUT_TOPIC}",
            "-p", "diagnostics_period_s:=0.1"]
    for parameter in parameters:
        args += ["-p", parameter]
    return bed.processes.start(INJECTOR, [sys.executable, "-m", "edt_tether.tools.inject", "--ros-args",
                                          *args])


def connect(bed: RosTestBed, msg_type: type) -> tuple[RosProbe, object, list, dict]:
    """A probe whose publisher and recorder are matched with the injector; its diagnostics."""
    probe = bed.probe()
    received = probe.record(OUT_TOPIC, msg_type)
    diagnostics = probe.watch_diagnostics()
    publisher = probe.publisher(IN_TOPIC, msg_type)
    wait_until(lambda: publisher.get_subscription_count() >= 1
               and probe.node.count_publishers(OUT_TOPIC) >= 1, START_TIMEOUT_S,
               "the injector's subscription and publisher", bed.processes)
    return probe, publisher, received, diagnostics


def counters_equal(diagnostics: dict, expected: dict[str, int]) -> bool:
    values = diagnostics.get(INJECTOR, {})
    return all(values.get(key, "0") == str(count) for key, count in expected.items())


def wait_counters(bed: RosTestBed, diagnostics: dict, expected: dict[str, int]) -> None:
    wait_until(lambda: counters_equal(diagnostics, expected), WAIT_S,
               f"the injector's counters {expected} on /diagnostics", bed.processes)


def _stamped(msg, step: int):
    msg.step = step
    msg.header.stamp = to_stamp(step * PERIOD_S)
    return msg


def command(step: int, res_u_ohm: float) -> ResistanceCommand:
    return _stamped(ResistanceCommand(res_u_ohm=res_u_ohm, mode=ResistanceCommand.MODE_LINEAR), step)


def actuator_state(step: int, applied_ohm: float) -> ActuatorState:
    return _stamped(ActuatorState(res_u_commanded_ohm=applied_ohm, res_u_applied_ohm=applied_ohm), step)


def publish_all(publisher, messages: Sequence) -> None:
    for msg in messages:
        publisher.publish(msg)


def test_drop_fraction_drops_exactly_the_seeded_draws_and_counts_them(ros) -> None:
    count, fraction, seed = 400, 0.3, 7
    probe = ros.probe()
    publisher = probe.publisher(IN_TOPIC, ResistanceCommand)
    # message_type auto: the injector takes the type from this publisher.
    start_injector(ros, f"drop_fraction:={fraction}", f"seed:={seed}")
    received = probe.record(OUT_TOPIC, ResistanceCommand)
    diagnostics = probe.watch_diagnostics()
    wait_until(lambda: publisher.get_subscription_count() >= 1
               and probe.node.count_publishers(OUT_TOPIC) >= 1, START_TIMEOUT_S, "the injector's endpoints",
               ros.processes)

    steps = range(1, count + 1)
    draws = random.Random(seed)
    kept = [step for step in steps if draws.random() >= fraction]
    publish_all(publisher, [command(step, 0.5 * step) for step in steps])
    wait_counters(ros, diagnostics, {"received": count, "dropped": count - len(kept), "forwarded": len(kept)})
    wait_until(lambda: len(received) >= len(kept), WAIT_S, f"{len(kept)} forwarded commands")

    assert [m.step for m in received] == kept
    assert [m.res_u_ohm for m in received] == [0.5 * step for step in kept]
    assert all(m.header.stamp == to_stamp(m.step * PERIOD_S) for m in received)
    # The seeded count is a plausible Binomial(400, 0.7) draw: within 4 sigma of the mean.
    assert abs(len(kept) - count * (1 - fraction)) <= 4 * math.sqrt(count * fraction * (1 - fraction))
    assert diagnostics[INJECTOR]["message_type"] == "ResistanceCommand"


def test_messages_wait_for_every_reader_of_the_output_then_go_in_order(ros) -> None:
    """With ``observer_count`` 1 the output writer needs two readers: with one, nothing is
    forwarded (what it wrote could be lost to the second, see JoinGate); then all, in order."""
    count = 5
    start_injector(ros, "observer_count:=1", "message_type:=ResistanceCommand")
    probe, publisher, received, diagnostics = connect(ros, ResistanceCommand)
    publish_all(publisher, [command(step, 10.0 + step) for step in range(count)])
    wait_counters(ros, diagnostics, {"received": count})
    time.sleep(HELD_FOR_S)
    assert received == []
    assert counters_equal(diagnostics, {"queued": count, "forwarded": 0, "delayed": 0})

    second: list[ResistanceCommand] = []
    probe.node.create_subscription(ResistanceCommand, OUT_TOPIC, second.append, OBSERVER_QOS)
    wait_until(lambda: len(received) == len(second) == count, WAIT_S, f"{count} commands at both readers",
               ros.processes)
    assert [m.step for m in received] == [m.step for m in second] == list(range(count))
    assert [m.res_u_ohm for m in second] == [10.0 + step for step in range(count)]
    # Matched once: the next one goes straight through.
    publisher.publish(command(count, 20.0))
    wait_counters(ros, diagnostics, {"forwarded": count + 1, "queued": 0, "delayed": 0})


def test_noise_and_bias_follow_the_seeded_gaussian_on_the_named_fields(ros) -> None:
    count, sigma_m, bias_m, seed = 400, 10.0, -5.0, 3
    start_injector(ros, "message_type:=TetherState", f"seed:={seed}", f"noise_std.x_m:={sigma_m}",
                   f"bias.y_m:={bias_m}")
    _probe, publisher, received, diagnostics = connect(ros, TetherState)
    x_m, y_m, tension_n = 1000.0, 2000.0, 0.25
    publish_all(publisher, [_stamped(TetherState(x_m=x_m, y_m=y_m, tension_n=tension_n), step)
                            for step in range(count)])
    wait_counters(ros, diagnostics, {"received": count, "perturbed": count, "forwarded": count})
    wait_until(lambda: len(received) >= count, WAIT_S, f"{count} forwarded states")

    gauss = random.Random(seed + 1)
    expected_x = [x_m + 0.0 + gauss.gauss(0.0, sigma_m) for _ in range(count)]
    assert [m.step for m in received] == list(range(count))
    assert [m.x_m for m in received] == expected_x
    assert {m.y_m for m in received} == {y_m + bias_m}
    assert {m.tension_n for m in received} == {tension_n}
    noise = [m.x_m - x_m for m in received]
    assert abs(statistics.fmean(noise)) <= 4 * sigma_m / math.sqrt(count)
    # The sample standard deviation of n normal draws has a relative spread of ~1/sqrt(2 n).
    assert abs(statistics.stdev(noise) / sigma_m - 1.0) <= 4 / math.sqrt(2 * count)


def test_freeze_holds_the_last_value_before_the_step_with_the_current_step_and_stamp(ros) -> None:
    start_injector(ros, "message_type:=ActuatorState", "freeze_from_step:=5")
    probe, publisher, received, diagnostics = connect(ros, ActuatorState)
    publish_all(publisher, [actuator_state(step, 10.0 * step) for step in range(1, 11)])
    wait_counters(ros, diagnostics, {"received": 10, "frozen": 6, "forwarded": 10})
    wait_until(lambda: len(received) >= 10, WAIT_S, "10 actuator states")
    assert [m.step for m in received] == list(range(1, 11))
    assert [m.res_u_applied_ohm for m in received] == [10.0, 20.0, 30.0, 40.0] + [40.0] * 6
    assert [m.res_u_commanded_ohm for m in received] == [10.0, 20.0, 30.0, 40.0] + [40.0] * 6
    assert all(m.header.stamp == to_stamp(m.step * PERIOD_S) for m in received)

    # Unfrozen at run time, step 11 passes; frozen again from 12, the snapshot is step 11's.
    [result] = probe.set_parameters(INJECTOR, {"freeze_from_step": -1})
    assert result.successful, result.reason
    publisher.publish(actuator_state(11, 110.0))
    wait_until(lambda: len(received) >= 11, WAIT_S, "the actuator state of step 11")
    [result] = probe.set_parameters(INJECTOR, {"freeze_from_step": 12})
    assert result.successful, result.reason
    publish_all(publisher, [actuator_state(step, 10.0 * step) for step in (12, 13)])
    wait_until(lambda: len(received) >= 13, WAIT_S, "the actuator states of steps 12 and 13")
    assert [m.res_u_applied_ohm for m in received[10:]] == [110.0, 110.0, 110.0]
    wait_counters(ros, diagnostics, {"received": 13, "frozen": 8, "forwarded": 13})


def test_sim_time_delay_holds_messages_until_the_clock_reaches_arrival_plus_delay(ros) -> None:
    arrival_s, delay_s = 1000.0, 100.0
    start_injector(ros, "message_type:=ResistanceCommand", "use_sim_time:=true", "delay_clock:=sim",
                   f"delay_s:={delay_s}")
    probe, publisher, received, diagnostics = connect(ros, ResistanceCommand)
    clock = probe.node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
    stamps: list[tuple[Time, dict[str, str]]] = []

    def on_array(array: DiagnosticArray) -> None:
        stamps.extend((array.header.stamp, {kv.key: kv.value for kv in status.values})
                      for status in array.status if status.name == INJECTOR)

    probe.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_array, DIAGNOSTICS_QOS)

    def seen_at(time_s: float, **values: str) -> bool:
        """/clock is best effort: publish it until a status stamped with it shows ``values``."""
        clock.publish(Clock(clock=to_stamp(time_s)))
        return any(stamp == to_stamp(time_s) and all(status.get(k) == v for k, v in values.items())
                   for stamp, status in list(stamps))

    # The diagnostics stamp is the node clock: it has taken the sim time before the messages come.
    wait_until(lambda: seen_at(arrival_s), WAIT_S, f"a status stamped {arrival_s:g} s", ros.processes)
    publish_all(publisher, [command(step, float(step)) for step in range(1, 6)])
    wait_until(lambda: seen_at(arrival_s, received="5", queued="5"), WAIT_S, "5 messages queued")
    # A status at arrival + delay - 0.1 s comes from a tick that checked the queue at that time.
    wait_until(lambda: seen_at(arrival_s + delay_s - 0.1, queued="5"), WAIT_S,
               "a status just before the release, still 5 queued")
    assert received == []
    wait_until(lambda: seen_at(arrival_s + delay_s + 0.001, queued="0", forwarded="5"), WAIT_S, "the release")
    wait_until(lambda: len(received) >= 5, WAIT_S, "the 5 delayed commands")
    assert [m.step for m in received] == [1, 2, 3, 4, 5]
    assert counters_equal(diagnostics, {"delayed": 5, "dropped": 0})


def test_out_of_range_value_at_start_up_exits_2_naming_the_parameter(ros) -> None:
    process = start_injector(ros, "message_type:=TetherState", "noise_std.x_m:=-1.0")
    assert process.popen.wait(START_TIMEOUT_S) == EXIT_CONFIG
    lines = [line for line in process.stderr().splitlines() if line.strip()]
    assert lines == ["inject_node: invalid parameter at start-up: noise_std.x_m = -1.0 must be a number in "
                     "[0, 1e+09]"]


def test_out_of_range_set_parameters_is_refused_naming_the_parameter(ros) -> None:
    start_injector(ros, "message_type:=TetherState", "drop_fraction:=0.25")
    probe, *_ = connect(ros, TetherState)
    refused = {"drop_fraction": (1.5, "Min: 0.0, Max: 1.0"),
               "bias.y_m": (2.0e9, "Min: -1000000000.0, Max: 1000000000.0"),
               "delay_clock": ("sim", "needs use_sim_time = true")}
    for name, (value, allowed) in refused.items():
        [result] = probe.set_parameters(INJECTOR, {name: value})
        assert not result.successful
        assert name in result.reason and allowed in result.reason, result.reason
    [value] = probe.get_parameters(INJECTOR, ["drop_fraction"])
    assert value.double_value == 0.25


@pytest.mark.serial  # wall-clock deadlines every 10 ms: run alone (make test)
def test_realtime_loop_with_10_percent_of_the_commands_dropped_converges(ros) -> None:
    """Issue 5: the injector between controller and actuator drops 10 % of the commands (seed 0:
    the first draw, 0.84, keeps command 0, which the realtime plant's priming waits for)."""
    fraction, seed = 0.1, 0
    scenario = Scenario(maneuver_time_s=10000.0, duration_s=11000.0)
    target = build(scenario).target
    raw_topic = f"{RESISTANCE_COMMAND_TOPIC}_raw"
    probe = ros.probe()
    states = probe.record(TETHER_STATE_TOPIC, TetherState)
    raw = probe.record(raw_topic, ResistanceCommand)
    commands = probe.record(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)
    applied = probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)
    diagnostics = probe.watch_diagnostics()
    params = write_params_files(ros.tmp_path, scenario, plant={
        "mode": "realtime", "real_time_factor": REAL_TIME_FACTOR, "observer_count": 1})
    ros.processes.start(INJECTOR, [sys.executable, "-m", "edt_tether.tools.inject", "--ros-args",
                                   "-p", f"input_topic:={raw_topic}", "-p", f"drop_fraction:={fraction}",
                                   "-p", f"seed:={seed}", "-p", "message_type:=ResistanceCommand"])
    ros.processes.start_node("controller_node", params["controller_node"],
                             ["-r", f"{RESISTANCE_COMMAND_TOPIC}:={raw_topic}"])
    for name in ("actuator_node", "plant_node"):
        ros.processes.start_node(name, params[name])
    final_step = round(scenario.duration_s / PERIOD_S)
    wait_until(lambda: any(m.step == final_step for m in raw), 2 * START_TIMEOUT_S + 60.0,
               f"the controller's command of the last step {final_step}", ros.processes)
    wait_until(lambda: counters_equal(diagnostics, {"received": len(raw)}), WAIT_S,
               "the injector's count of every raw command", ros.processes)

    draws = random.Random(seed)
    kept = [m.step for m in raw if draws.random() >= fraction]
    dropped = len(raw) - len(kept)
    wait_counters(ros, diagnostics, {"received": len(raw), "dropped": dropped, "forwarded": len(kept)})
    wait_until(lambda: applied and applied[-1].step == kept[-1], WAIT_S, "the last actuator state",
               ros.processes)
    assert 0.05 * len(raw) <= dropped <= 0.15 * len(raw)
    assert [m.step for m in commands] == kept
    # No dropped command reached the actuator; the rest did unless a loaded machine made the
    # actuator skip one (its reader keeps the newest 10 in realtime).
    applied_steps = [m.step for m in applied]
    assert set(applied_steps) <= set(kept)
    assert len(applied_steps) >= 0.95 * len(kept)
    assert applied[-1].rejected_command_count == 0
    wait_until(lambda: diagnostics.get("plant_node", {}).get("phase") == "finished", WAIT_S,
               "the plant's phase 'finished'", ros.processes)
    wait_for_step(states, final_step, f"the probe's state {final_step}", ros.processes)
    # Each dropped command is a period the plant integrated with the previous value.
    assert int(diagnostics["plant_node"]["late_steps"]) >= dropped
    final = states[-1]
    assert final.step == final_step
    assert abs(final.x_m - target.x_m) <= scenario.convergence_x_tolerance_m
