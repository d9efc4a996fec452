"""The supervision policy of ``edt launch`` (ROS-free): what a node's exit means, when a stall
is one, and when a scheduled kill is due. The processes themselves (start, respawn, signals)
are :mod:`edt_tether.tools.processes`'; :func:`~edt_tether.tools.launcher.run_launch` asks this
module and acts.

Rules
- The controller and the actuator (:data:`RESPAWNABLE`) may be respawned when the plan says
  ``on_node_exit: respawn``, each up to ``max_respawns`` times; one more exit ends the run.
- The plant is never respawned: it holds the simulated world, and a new one would restart it
  at t = 0. An injector (``edt inject``) that exits ends the run too: the loop has lost a link.
- Every other exit ends the run (exit 3), its reason in brackets in the message: the policy
  (``on_node_exit: stop``), ``respawn limit reached``, ``the plant is never respawned``.
- A started run stalls when no loop message arrives for :func:`stall_timeout_s` of wall time,
  except within :data:`RESPAWN_GRACE_S` of a node's exit (a respawned node takes a moment to
  rejoin: imports, configure, the join gate).
- A kill (:class:`KillSchedule`) is due at the first state the launcher sees at or after its
  sim time.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum
from typing import Any

from edt_tether.contract import ACTUATOR_NODE, CONTROLLER_NODE, PLANT_NODE
from edt_tether.model.errors import ParameterError

#: The nodes a respawn may restart.
RESPAWNABLE = (CONTROLLER_NODE, ACTUATOR_NODE)
#: ``on_node_exit`` values.
POLICIES = ("stop", "respawn")
#: Wall time without any loop message after which a started lockstep run counts as stalled (s).
STALL_S = 3.0
#: No stall is reported for this long after a node's exit (s).
RESPAWN_GRACE_S = 10.0


class Action(Enum):
    """What the launcher does about a process that exited."""

    RESPAWN = "respawn"
    STOP = "stop"


@dataclass(frozen=True)
class ExitVerdict:
    """The decision on one exit: ``action`` and, for STOP, the reason (``policy``)."""

    action: Action
    policy: str = ""
    #: For RESPAWN: the number of this respawn (1 for the first).
    respawn_number: int = 0


class Supervisor:
    """The exit and stall rules of one run (see the module docstring).

    Raises
    ------
    ParameterError
        ``on_node_exit`` not in :data:`POLICIES`, ``max_respawns`` not an integer >= 0.
    """

    def __init__(self, on_node_exit: str = "stop", max_respawns: int = 3) -> None:
        if on_node_exit not in POLICIES:
            raise ParameterError(f"on_node_exit = {on_node_exit!r} must be one of {', '.join(POLICIES)}")
        if not (isinstance(max_respawns, int) and not isinstance(max_respawns, bool) and max_respawns >= 0):
            raise ParameterError(f"max_respawns = {max_respawns!r} must be an integer >= 0")
        self.on_node_exit = on_node_exit
        self.max_respawns = max_respawns
        self.last_exit_s = -math.inf

    def node_exited(self, name: str, respawns: int, now_s: float) -> ExitVerdict:
        """The verdict on node ``name`` exiting after ``respawns`` respawns, at wall time ``now_s``."""
        self.last_exit_s = now_s
        if name not in RESPAWNABLE:
            return ExitVerdict(Action.STOP, "the plant is never respawned" if name == PLANT_NODE
                               else f"{name} is never respawned")
        if self.on_node_exit != "respawn":
            return ExitVerdict(Action.STOP, f"on_node_exit: {self.on_node_exit}")
        if respawns >= self.max_respawns:
            return ExitVerdict(Action.STOP, "respawn limit reached")
        return ExitVerdict(Action.RESPAWN, respawn_number=respawns + 1)

    def watching_stall(self, now_s: float) -> bool:
        """Whether a stall counts at wall time ``now_s`` (not within the grace after an exit)."""
        return now_s - self.last_exit_s >= RESPAWN_GRACE_S


def stall_timeout_s(mode: str, control_period_s: float, real_time_factor: float) -> float:
    """Wall time without a loop message that makes a started run stalled (s): :data:`STALL_S`,
    in realtime at least three wall periods."""
    if mode == "lockstep":
        return STALL_S
    return max(STALL_S, 3.0 * control_period_s / real_time_factor)


class KillSchedule:
    """Scheduled kills (objects with ``node``, ``at_s``), each due once, in sim-time order, at
    the first state step at or after ``at_s`` (step = ceil(at_s / control_period_s))."""

    def __init__(self, kills: Iterable[Any], control_period_s: float) -> None:
        self._pending = sorted(kills, key=lambda fault: fault.at_s)
        self._steps = [math.ceil(fault.at_s / control_period_s - 1e-9) for fault in self._pending]

    def __bool__(self) -> bool:
        return bool(self._pending)

    def due(self, newest_step: int) -> list[Any]:
        """The kills due once the newest state seen is ``newest_step``; each is returned once."""
        fired = []
        while self._pending and newest_step >= self._steps[0]:
            fired.append(self._pending.pop(0))
            self._steps.pop(0)
        return fired
