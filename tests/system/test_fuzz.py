"""Fuzzing each node's loop subscription with random and malformed messages (issue 5).

Each node runs alone as a process; the test plays the rest of the loop. Hypothesis draws
bursts of 1-4 messages and a closing NaN one (``MAX_EXAMPLES`` bursts per node, derandomized:
the same messages on every run): plausible values, NaN, +-inf, huge, negative and tiny numbers, out-of-range
enums, stamps exact / within the 1 us tolerance / off / random, and steps that are new,
duplicate, stale, ahead, beyond ``max_step_jump`` or random. An oracle written here from
the nodes' documented rules (module docstrings of common.py and each node) says which
counter each message must raise; after every burst the test waits until the node's
/diagnostics counters equal the oracle's totals, so a wrong verdict is caught at its burst.

At the end: the node is alive and answers a parameter get, no callback raised, nothing it
published has a non-finite float, and its outputs are the ones the oracle expects (the
actuator: one ActuatorState per accepted command with the applied value and the refusal
count; the plant: one new state per accepted actuator state; the controller: commands only
for accepted steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
from edt_tether.nodes.common import ACTUATOR_STATE_TOPIC, RESISTANCE_COMMAND_TOPIC, TETHER_STATE_TOPIC
from edt_tether.scenario import Scenario, build
from edt_tether.tools.inject import float_fields
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from rcl_interfaces.msg import ParameterType
from system_harness import START_TIMEOUT_S, RosProbe, RosTestBed, stand_in_for_plant_peers, wait_until

PERIOD_S = 10.0
PERIOD_NS = 10_000_000_000
STAMP_TOLERANCE_NS = 1000
MAX_STEP_JUMP = 5
#: Refused steps in a row (each newer than the previous by at most the jump) that resynchronise.
RESYNC = 3
MAX_EXAMPLES = 120
MAX_BURST = 4
WAIT_S = 20.0
#: Actuator: commands above this are refused (its default max_command_ohm).
MAX_COMMAND_OHM = 1.0e6
#: Controller: |x|, |y| beyond this is not a relative position.
POSITION_LIMIT_M = 1.0e7
SPECIAL = (math.nan, math.inf, -math.inf, -1.0, -5e-324, 0.0, 5e-324, 1.0e6, 1.0e6 + 1.0, 1.0e7 + 1.0,
           1.0e12, 1.0e308, -1.0e308)
NODE_ARGS = ("-p", f"max_step_jump:={MAX_STEP_JUMP}", "-p", "diagnostics_period_s:=0.05")
INT32_MAX = 2**31 - 1
#: Largest applied resistance the plant fuzz sends (ohm), so that the model keeps running.
APPLIED_MAX_OHM = 200.0


@dataclass
class Oracle:
    """What the node must have counted and accepted so far, by the documented rules."""

    counters: dict[str, int]
    last: int | None = None
    refused_steps: list[int] = field(default_factory=list)
    accepted: list[Any] = field(default_factory=list)

    def step_verdict(self, step: int) -> str:
        """common.StepSequence's documented rule: newer by <= max_step_jump, or 3 refused in a row
        each newer than the previous by <= max_step_jump (then it follows them)."""
        previous = -1 if self.last is None else self.last
        if 0 < step - previous <= MAX_STEP_JUMP:
            self.last, self.refused_steps = step, []
            return "ok"
        follows = bool(self.refused_steps) and 0 < step - self.refused_steps[-1] <= MAX_STEP_JUMP
        self.refused_steps = [*self.refused_steps, step] if follows else [step]
        if len(self.refused_steps) == RESYNC:
            self.last, self.refused_steps = step, []
            return "ok"
        return "stale" if step <= previous else "jump"


def stamp_ok(msg: Any) -> bool:
    stamp = msg.header.stamp
    return abs(stamp.sec * 1_000_000_000 + stamp.nanosec - msg.step * PERIOD_NS) <= STAMP_TOLERANCE_NS


def finite_non_negative(msg: Any, finite: tuple[str, ...], non_negative: tuple[str, ...]) -> bool:
    return (all(math.isfinite(getattr(msg, name)) for name in finite)
            and all(getattr(msg, name) >= 0.0 for name in non_negative))


@st.composite
def float_value(draw, plausible: st.SearchStrategy[float]) -> float:
    kind = draw(st.integers(0, 9))
    if kind < 8:
        return draw(plausible)
    if kind == 8:
        return draw(st.sampled_from(SPECIAL))
    return draw(st.floats(allow_nan=True, allow_infinity=True))


@st.composite
def step_and_stamp(draw, reference: int) -> tuple[int, int, int]:
    """(step, stamp sec, stamp nanosec) around ``reference`` (the next step the node expects)."""
    kind = draw(st.integers(0, 9))
    if kind < 5:
        step = reference
    elif kind == 5:
        step = max(0, reference - draw(st.integers(1, 3)))          # duplicate / stale
    elif kind == 6:
        step = reference + draw(st.integers(1, MAX_STEP_JUMP + 2))  # ahead, maybe beyond the jump
    else:
        step = draw(st.integers(0, 2**32 - 1))
    exact_ns = step * PERIOD_NS
    stamp_kind = draw(st.integers(0, 9))
    if stamp_kind < 7:
        offset_ns = 0
    elif stamp_kind == 7:
        offset_ns = draw(st.integers(-STAMP_TOLERANCE_NS, STAMP_TOLERANCE_NS))
    elif stamp_kind == 8:
        offset_ns = draw(st.sampled_from((-1, 1))) * draw(st.integers(STAMP_TOLERANCE_NS + 1, 10**12))
    else:
        return step, draw(st.integers(-(2**31), INT32_MAX)), draw(st.integers(0, 2**32 - 1))
    total_ns = max(0, exact_ns + offset_ns)
    if total_ns // 1_000_000_000 > INT32_MAX:  # not representable: a random (mismatching) stamp
        return step, draw(st.integers(0, INT32_MAX)), draw(st.integers(0, 999_999_999))
    return step, total_ns // 1_000_000_000, total_ns % 1_000_000_000


def _stamp(msg: Any, step_stamp: tuple[int, int, int]) -> Any:
    msg.step, msg.header.stamp.sec, msg.header.stamp.nanosec = step_stamp
    return msg


# ---- per node: message strategy, validity rule, what an accepted message changes

@dataclass
class Target:
    node: str
    in_topic: str
    in_type: type
    out_topic: str
    out_type: type
    counter_prefix: str   # rejected_<x> / stale_<x> / jump_<x>

    def counter(self, verdict: str) -> str:
        return f"{verdict}_{self.counter_prefix}"


ACTUATOR = Target("actuator_node", RESISTANCE_COMMAND_TOPIC, ResistanceCommand, ACTUATOR_STATE_TOPIC,
                  ActuatorState, "commands")
CONTROLLER = Target("controller_node", TETHER_STATE_TOPIC, TetherState, RESISTANCE_COMMAND_TOPIC,
                    ResistanceCommand, "states")
PLANT = Target("plant_node", ACTUATOR_STATE_TOPIC, ActuatorState, TETHER_STATE_TOPIC, TetherState,
               "actuator_states")


def actuator_message(draw, oracle: Oracle) -> ResistanceCommand:
    reference = 1 if oracle.last is None else oracle.last + 1
    msg = ResistanceCommand(
        res_u_ohm=draw(float_value(st.floats(0.0, 1.0e3))),
        mode=draw(st.one_of(st.integers(0, 3), st.integers(0, 255))),
        x_ref_m=draw(float_value(st.floats(-5.0e3, 5.0e3))),
        x_ref_dot_m_s=draw(float_value(st.floats(-1.0, 1.0))))
    return _stamp(msg, draw(step_and_stamp(reference)))


def actuator_valid(msg: ResistanceCommand) -> bool:
    return (finite_non_negative(msg, ("res_u_ohm", "x_ref_m", "x_ref_dot_m_s"), ("res_u_ohm",))
            and msg.res_u_ohm <= MAX_COMMAND_OHM and msg.mode <= 3 and stamp_ok(msg))


_STATE_FLOATS = ("x_m", "y_m", "x_dot_m_s", "y_dot_m_s", "tension_n", "current_a", "emf_v", "alpha_rad",
                 "radius_of_curvature_m", "res_total_ohm", "res_u_ohm")
_STATE_NON_NEGATIVE = ("tension_n", "alpha_rad", "radius_of_curvature_m", "res_total_ohm", "res_u_ohm")


def controller_message(draw, oracle: Oracle, start: Any) -> TetherState:
    reference = 0 if oracle.last is None else oracle.last + 1
    around = {"x_m": (start.x_m, 200.0), "y_m": (start.y_m, 200.0), "x_dot_m_s": (0.0, 0.05),
              "y_dot_m_s": (0.0, 0.05), "tension_n": (0.5, 0.5), "current_a": (0.0, 2.0),
              "emf_v": (0.0, 500.0), "alpha_rad": (0.05, 0.05), "radius_of_curvature_m": (5.0e4, 5.0e4),
              "res_total_ohm": (60.0, 50.0), "res_u_ohm": (50.0, 50.0)}
    # Eleven fields, each garbage one time in five, would leave few valid states: half are clean.
    clean = draw(st.booleans())
    values = {name: draw(st.floats(centre - spread, centre + spread) if clean
                         else float_value(st.floats(centre - spread, centre + spread)))
              for name, (centre, spread) in around.items()}
    msg = TetherState(**values, status=draw(st.one_of(st.integers(0, 3), st.integers(0, 255))))
    return _stamp(msg, draw(step_and_stamp(reference)))


def controller_valid(msg: TetherState) -> bool:
    return (finite_non_negative(msg, _STATE_FLOATS, _STATE_NON_NEGATIVE)
            and max(abs(msg.x_m), abs(msg.y_m)) <= POSITION_LIMIT_M and msg.status <= 3 and stamp_ok(msg))


def plant_message(draw, oracle: Oracle) -> ActuatorState:
    # Finite values are folded into [0, 200] ohm, so that the model keeps running;
    # test_fuzz_plant_node checks the refusal of a resistance beyond max_applied_res_u_ohm.
    applied = draw(float_value(st.floats(0.0, 200.0)))
    if math.isfinite(applied) and applied > APPLIED_MAX_OHM:
        applied = math.fmod(applied, APPLIED_MAX_OHM)
    msg = ActuatorState(res_u_commanded_ohm=draw(float_value(st.floats(0.0, 1.0e3))),
                        res_u_applied_ohm=applied)
    return _stamp(msg, draw(step_and_stamp(len(oracle.accepted))))


def plant_verdict(msg: ActuatorState, oracle: Oracle) -> str:
    """plant_node's rules in lockstep while running at state k = len(accepted): fields, stamp;
    a step <= k - 1 is stale, > k is refused, k advances the plant (a state k + 1 follows)."""
    if not (finite_non_negative(msg, ("res_u_commanded_ohm", "res_u_applied_ohm"),
                                ("res_u_commanded_ohm", "res_u_applied_ohm")) and stamp_ok(msg)):
        return "rejected"
    state_step = len(oracle.accepted)
    if msg.step < state_step:
        return "stale"
    return "rejected" if msg.step > state_step else "ok"


# ---- the run

def diagnostic_counts(diagnostics: dict, node: str, keys: list[str]) -> dict[str, int]:
    values = diagnostics.get(node, {})
    return {key: int(values.get(key, "0") or 0) for key in keys}


def float_values(msg: Any) -> list[float]:
    return [getattr(msg, name) for name in float_fields(type(msg))]


def fuzz(bed: RosTestBed, probe: RosProbe, target: Target, make, verdict, outputs: list,
         expected_outputs, publisher: Any = None) -> Oracle:
    """Publish the bursts; after each, wait for the counters and outputs the oracle expects."""
    keys = [target.counter(v) for v in ("rejected", "stale", "jump")]
    oracle = Oracle(counters=dict.fromkeys(keys, 0))
    diagnostics = probe.watch_diagnostics()
    publisher = publisher or probe.publisher(target.in_topic, target.in_type)
    wait_until(lambda: publisher.get_subscription_count() >= 1 and target.node in diagnostics,
               START_TIMEOUT_S, f"{target.node}'s subscription and /diagnostics", bed.processes)

    @settings(max_examples=MAX_EXAMPLES, deadline=None, derandomize=True, database=None,
              phases=[Phase.generate], suppress_health_check=list(HealthCheck))
    @given(st.data())
    def bursts(data: st.DataObject) -> None:
        for _ in range(data.draw(st.integers(1, MAX_BURST))):
            msg = make(data.draw, oracle)
            result = verdict(msg, oracle)
            if result == "ok":
                oracle.accepted.append(msg)
            else:
                oracle.counters[target.counter(result)] += 1
            publisher.publish(msg)
        # A NaN closes each burst: once it is counted, the node has taken every message before it
        # (one writer, in order), so no burst can overrun the node's reader history of 10.
        closing = make(data.draw, oracle)
        setattr(closing, float_fields(target.in_type)[0], math.nan)
        assert verdict(closing, oracle) == "rejected"
        oracle.counters[target.counter("rejected")] += 1
        publisher.publish(closing)
        expected = dict(oracle.counters)
        count = expected_outputs(oracle)
        wait_until(lambda: diagnostic_counts(diagnostics, target.node, keys) == expected
                   and len(outputs) >= count, WAIT_S,
                   f"{target.node} counters {expected} and {count} outputs (last sent: {msg})", bed.processes)

    bursts()
    assert diagnostics[target.node].get("callback_errors", "0") == "0"
    assert sum(oracle.counters.values()) > MAX_EXAMPLES // 2, oracle.counters  # the fuzz did refuse
    bad = [m for m in outputs if not all(math.isfinite(v) for v in float_values(m))]
    assert bad == [], f"{target.node} published non-finite values: {bad[:3]}"
    return oracle


def answers(probe: RosProbe, node: Any) -> None:
    assert node.alive(), f"{node.name} exited with {node.popen.returncode}"
    [value] = probe.get_parameters(node.name, ["control_period_s"])
    assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, PERIOD_S)


def test_fuzz_actuator_node(ros) -> None:
    node = ros.processes.start_node("actuator_node", extra=NODE_ARGS)
    probe = ros.probe()
    outputs = probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)
    refusals_before: list[int] = []

    def verdict(msg: ResistanceCommand, oracle: Oracle) -> str:
        if not actuator_valid(msg):
            return "rejected"
        result = oracle.step_verdict(msg.step)
        if result == "ok":
            refusals_before.append(sum(oracle.counters.values()))
        return result

    oracle = fuzz(ros, probe, ACTUATOR, actuator_message, verdict, outputs, lambda o: len(o.accepted))
    # One ActuatorState per accepted command, with the refusals so far; the ideal actuator applies it.
    got = [(m.step, m.res_u_commanded_ohm, m.rejected_command_count) for m in outputs]
    assert got == [(m.step, m.res_u_ohm, n) for m, n in zip(oracle.accepted, refusals_before, strict=True)]
    # The wiper moves by (command - wiper): exact up to the rounding of that difference.
    assert all(math.isclose(m.res_u_applied_ohm, m.res_u_commanded_ohm, rel_tol=1e-12, abs_tol=1e-9)
               for m in outputs)
    faults = [m.fault for m in outputs]
    expected_faults = [ActuatorState.FAULT_INVALID_COMMAND if n > previous else ActuatorState.FAULT_NONE
                       for previous, n in zip([0, *refusals_before[:-1]], refusals_before, strict=True)]
    assert faults == expected_faults
    answers(probe, node)


def test_fuzz_controller_node(ros) -> None:
    start = build(Scenario()).start  # the controller's defaults: Fig. 8, 10 -> 50 ohm, quadrant 3
    node = ros.processes.start_node("controller_node", extra=NODE_ARGS)
    probe = ros.probe()
    outputs = probe.record(RESISTANCE_COMMAND_TOPIC, ResistanceCommand)

    def verdict(msg: TetherState, oracle: Oracle) -> str:
        return oracle.step_verdict(msg.step) if controller_valid(msg) else "rejected"

    oracle = fuzz(ros, probe, CONTROLLER, lambda draw, o: controller_message(draw, o, start), verdict,
                  outputs, lambda o: 0)
    # A command answers an accepted state (until a divergence stops the law), with its stamp.
    accepted = {m.step: m.header.stamp for m in oracle.accepted}
    assert accepted, "no state was accepted"
    assert outputs, "the controller answered no state"
    assert all(m.step in accepted and m.header.stamp == accepted[m.step] for m in outputs)
    assert all(m.res_u_ohm >= 0.0 and m.mode <= 3 for m in outputs)
    answers(probe, node)


def test_fuzz_plant_node(ros) -> None:
    probe = ros.probe()
    outputs, publisher = stand_in_for_plant_peers(probe)
    # no lockstep timeout: a slow burst must not let the plant step on its own
    node = ros.processes.start_node("plant_node", extra=(*NODE_ARGS[2:], "-p", "lockstep_timeout_s:=0.0"))
    wait_until(lambda: len(outputs) >= 1, START_TIMEOUT_S, "the plant's state 0", ros.processes)

    oracle = fuzz(ros, probe, PLANT, plant_message, plant_verdict, outputs, lambda o: len(o.accepted) + 1,
                  publisher)
    step = len(oracle.accepted)
    assert [m.step for m in outputs] == list(range(step + 1))
    assert [m.res_u_ohm for m in outputs[1:]] == [m.res_u_applied_ohm for m in oracle.accepted]
    assert all(m.status != TetherState.STATUS_FAULT for m in outputs)

    # An applied resistance beyond max_applied_res_u_ohm (default 1e6 ohm, the laws' open-circuit
    # command) is refused as out of range and counted; the next valid one is applied.
    diagnostics = probe.latest_diagnostics
    rejected = oracle.counters["rejected_actuator_states"] + 1
    for applied_ohm in (1.0e300, 20.0):
        msg = ActuatorState(res_u_commanded_ohm=20.0, res_u_applied_ohm=applied_ohm)
        publisher.publish(_stamp(msg, (step, step * 10, 0)))
    wait_until(lambda: len(outputs) >= step + 2
               and diagnostics["plant_node"].get("rejected_actuator_states") == str(rejected), WAIT_S,
               f"state {step + 1} and rejected_actuator_states {rejected}", ros.processes)
    status = diagnostics["plant_node"]
    assert "res_u_applied_ohm = 1e+300 is beyond +-1e+06" in status["last_error"]
    assert outputs[step + 1].step == step + 1 and outputs[step + 1].res_u_ohm == 20.0
    assert all(math.isfinite(v) for m in outputs for v in float_values(m))
    answers(probe, node)

