"""When the launcher's observer has every sample of a run (tools/observer.py, issue 12): the
newest sample each loop writer reported writing, not a quiet period. Without rclpy."""

from __future__ import annotations

import subprocess
import sys

from edt_tether.contract import ACTUATOR_STATE_TOPIC, RESISTANCE_COMMAND_TOPIC, TETHER_STATE_TOPIC
from edt_tether.tools.faults import InjectFault, LaunchPlan
from edt_tether.tools.observer import counted_topics, unreceived

LOOP_TOPICS = (TETHER_STATE_TOPIC, RESISTANCE_COMMAND_TOPIC, ACTUATOR_STATE_TOPIC)
ALL_300 = {TETHER_STATE_TOPIC: 300, RESISTANCE_COMMAND_TOPIC: 300, ACTUATOR_STATE_TOPIC: 300}


def test_the_observer_module_imports_without_rclpy() -> None:
    code = "import sys, edt_tether.tools.observer; print('rclpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


def test_every_reported_sample_received_leaves_nothing_to_wait_for() -> None:
    assert unreceived(ALL_300, ALL_300) == []
    # a report older than the samples (diagnostics go out once a second) waits for nothing
    assert unreceived(ALL_300, {TETHER_STATE_TOPIC: 250}) == []


def test_commands_held_behind_a_resent_one_are_waited_for_however_long_it_was_quiet() -> None:
    """The case of issue 12: the commands of steps 271-300 held back by the reader until the
    controller's writer resends 271; silence in the meantime is no end of the run."""
    newest = dict(ALL_300, **{RESISTANCE_COMMAND_TOPIC: 270})
    assert unreceived(newest, ALL_300) == [
        "ResistanceCommand up to step 300 (controller_node last_step; newest received: step 270)"]


def test_each_topic_waits_for_its_own_writers_report() -> None:
    newest = {TETHER_STATE_TOPIC: 296, ACTUATOR_STATE_TOPIC: 300}
    assert unreceived(newest, ALL_300) == [
        "TetherState up to step 300 (plant_node step; newest received: step 296)",
        "ResistanceCommand up to step 300 (controller_node last_step; none received)"]
    # no report yet: nothing known to wait for on that topic
    assert unreceived({}, {ACTUATOR_STATE_TOPIC: 3}) == [
        "ActuatorState up to step 3 (actuator_node step; none received)"]


def test_a_topic_read_from_an_injector_is_not_counted() -> None:
    assert counted_topics(LaunchPlan()) == LOOP_TOPICS
    # the observer reads the commands after the injector (which reports no step) ...
    commands = LaunchPlan(injections=(InjectFault(RESISTANCE_COMMAND_TOPIC, {"drop_fraction": 0.1}),))
    assert counted_topics(commands) == (TETHER_STATE_TOPIC, ACTUATOR_STATE_TOPIC)
    newest = dict(ALL_300, **{RESISTANCE_COMMAND_TOPIC: 299})  # the injector dropped command 300
    assert unreceived(newest, ALL_300, counted_topics(commands)) == []
    # ... but the plant's states at the plant itself
    states = LaunchPlan(injections=(InjectFault(TETHER_STATE_TOPIC, {"drop_fraction": 0.1}),))
    assert counted_topics(states) == LOOP_TOPICS
