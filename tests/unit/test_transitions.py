"""Lifecycle transition availability and the refusal's words, without rclpy."""

from __future__ import annotations

from edt_tether.protocol.transitions import refusal, transition_available

#: rclpy's available_transitions of an unconfigured node: (id, label, start id, start, goal id, goal).
UNCONFIGURED = ((1, "configure", 1, "unconfigured", 10, "configuring"),
                (5, "shutdown", 1, "unconfigured", 12, "shuttingdown"))


def test_a_transition_is_found_by_label_or_else_by_id() -> None:
    assert transition_available("configure", 0, UNCONFIGURED)
    assert not transition_available("activate", 1, UNCONFIGURED)  # the label decides when given
    assert transition_available("", 5, UNCONFIGURED)
    assert not transition_available("", 3, UNCONFIGURED)
    assert not transition_available("configure", 1, ())


def test_the_refusal_names_the_request_the_state_and_what_is_available() -> None:
    assert refusal("activate", 3, "unconfigured", UNCONFIGURED) == (
        "lifecycle transition activate refused: not available in state 'unconfigured' "
        "(available: configure, shutdown)")
    assert refusal("", 3, "finalized", ()) == (
        "lifecycle transition 3 refused: not available in state 'finalized' (available: none)")
