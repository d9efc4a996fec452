"""JoinGate: a (re)joining node answers the newest valid sample of the history burst only."""

from __future__ import annotations

import time
from types import SimpleNamespace

from edt_tether.contract import LOOP_WRITER_DEPTH
from edt_tether.protocol.join import JoinGate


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


def test_join_gate_holds_until_its_writer_has_matched_every_reader() -> None:
    """The second condition: with ``ready`` false the window's end releases nothing."""
    matched = {"readers": 1}
    gate = JoinGate(settle_s=0.0, ready=lambda: matched["readers"] >= 2)
    assert not gate.is_open  # no window, but a reader to wait for: step 0 is held
    assert not gate.admit(_Msg(step=0, ok=True))
    assert not gate.admit(_Msg(step=1, ok=True))
    processed: list[_Msg] = []
    time.sleep(0.01)
    assert gate.release(lambda m: m.ok, processed.append) == 0
    assert processed == [] and not gate.is_open and gate.newest_held_step() == 1
    assert gate.held_for_s() >= 0.01
    matched["readers"] = 2
    assert gate.release(lambda m: m.ok, processed.append) == 1
    assert [m.step for m in processed] == [1] and gate.is_open and gate.held_for_s() == 0.0


def test_join_gate_needs_both_the_window_and_the_readers() -> None:
    gate = JoinGate(settle_s=0.05, ready=lambda: True)
    gate.admit(_Msg(step=0, ok=True))
    processed: list[_Msg] = []
    assert gate.release(lambda m: m.ok, processed.append) == 0 and processed == []
    time.sleep(0.06)
    gate.release(lambda m: m.ok, processed.append)
    assert [m.step for m in processed] == [0]


def test_join_gate_refuses_invalid_samples_without_waiting_for_the_readers() -> None:
    """A refusal sends nothing: after the window it goes to the callback while valid ones wait."""
    gate = JoinGate(settle_s=0.01, ready=lambda: False)
    for msg in (_Msg(step=0, ok=True), _Msg(step=1, ok=False)):
        gate.admit(msg)
    processed: list[_Msg] = []
    assert gate.release(lambda m: m.ok, processed.append) == 0 and processed == []  # in the window
    time.sleep(0.02)
    assert gate.release(lambda m: m.ok, processed.append) == 0
    assert [m.step for m in processed] == [1] and gate.newest_held_step() == 0 and not gate.is_open
    gate.admit(_Msg(step=2, ok=False))  # arrives while the readers are missing
    gate.release(lambda m: m.ok, processed.append)
    assert [m.step for m in processed] == [1, 2] and gate.newest_held_step() == 0


def test_a_gate_waiting_for_its_readers_reports_after_2_s_then_every_10_s(monkeypatch) -> None:
    from edt_tether.protocol import join

    now = {"s": 50.0}
    monkeypatch.setattr(join.time, "monotonic", lambda: now["s"])
    matched = {"readers": 0}
    gate = JoinGate(settle_s=0.0, ready=lambda: matched["readers"] >= 1)
    assert not gate.wait_report_due()  # nothing held yet
    gate.admit(_Msg(step=0, ok=True))
    reports = []
    for tenth in range(1, 250):  # 24.9 s of ticks, every 0.1 s
        now["s"] = 50.0 + tenth / 10
        if gate.wait_report_due():
            reports.append(round(gate.held_for_s(), 1))
    assert reports == [2.0, 12.0, 22.0]
    matched["readers"] = 1
    now["s"] += 100.0
    assert not gate.wait_report_due()  # matched: nothing to report
    assert not JoinGate(settle_s=1.0).wait_report_due()  # no writer to wait for
