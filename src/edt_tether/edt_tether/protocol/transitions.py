"""Whether a requested lifecycle transition is available (ROS-free), and the refusal's words.

rclpy's change_state service raises out of the executor (the process dies) on a transition
the current state does not have, e.g. a second ``ros2 lifecycle set plant_node configure``;
the managed-node base (``nodes/common.py``) answers such a request with success = false and
:func:`refusal` instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

#: rclpy's ``available_transitions``: (id, label, start id, start label, goal id, goal label).
Transitions = Sequence[tuple[Any, ...]]


def transition_available(label: str, transition_id: int, available: Transitions) -> bool:
    """Whether the request (by ``label``; an empty label: by ``transition_id``) is available."""
    return any((label and label == name) or (not label and transition_id == number)
               for number, name, *_ in available)


def refusal(label: str, transition_id: int, state: str, available: Transitions) -> str:
    """The warning of a refused transition: what was asked, the state, what is available."""
    names = ", ".join(name for _number, name, *_ in available) or "none"
    return (f"lifecycle transition {label or transition_id} refused: not available in state "
            f"{state!r} (available: {names})")
