"""JoinGate: a (re)joining node answers the newest valid sample of the history burst only."""

from __future__ import annotations

import time
from types import SimpleNamespace

from edt_tether.nodes.common import LOOP_WRITER_DEPTH, JoinGate


class _Msg(SimpleNamespace):
    pass


def test_join_gate_processes_the_newest_valid_sample_and_every_invalid_one() -> None:
    gate = JoinGate(settle_s=0.05)
    burst = [_Msg(step=s, ok=True) for s in range(62, 70)]
    burst += [_Msg(step=10**9, ok=False), _Msg(step=70, ok=True)]
    assert not any(gate.admit(msg) for msg in burst)
    processed: list[_Msg] = []
    assert gate.release(lambda m: m.ok, processed.append) == 0  # window not over yet
    time.sleep(0.06)
    superseded = gate.release(lambda m: m.ok, processed.append)
    assert [m.step for m in processed] == [10**9, 70]  # in arrival order: the invalid one, the newest
    assert superseded == 8
    assert gate.is_open and gate.admit(_Msg(step=71, ok=True))
    assert gate.release(lambda m: m.ok, processed.append) == 0  # once only


def test_join_gate_at_a_normal_start_answers_step_zero() -> None:
    gate = JoinGate(settle_s=0.0)
    assert gate.is_open and gate.admit(_Msg(step=0))
    gate = JoinGate(settle_s=0.01)
    gate.admit(_Msg(step=0, ok=True))
    time.sleep(0.02)
    processed: list[_Msg] = []
    assert gate.release(lambda m: m.ok, processed.append) == 0
    assert [m.step for m in processed] == [0]


def test_join_gate_holds_a_bounded_burst() -> None:
    gate = JoinGate(settle_s=0.01)
    for step in range(5 * LOOP_WRITER_DEPTH):
        gate.admit(_Msg(step=step, ok=True))
    time.sleep(0.02)
    processed: list[_Msg] = []
    assert gate.release(lambda m: m.ok, processed.append) == 2 * LOOP_WRITER_DEPTH - 1
