"""What ``edt launch`` does besides running the scenario: supervision and scheduled faults.

A scenario file may carry a ``launch:`` mapping next to the :class:`~edt_tether.scenario.Scenario`
keys (``edt simulate`` ignores it: none of it means anything offline)::

    launch:
      on_node_exit: respawn        # stop (default) | respawn
      max_respawns: 3              # per node; one more exit stops the run
      parameters:                  # node parameters on top of the scenario's (ROS names)
        plant_node: {lockstep_timeout_s: 0.5}
      faults:
        - kill: controller_node    # controller_node | actuator_node | plant_node
          at_s: 10000.0            # sim time of the newest state the launcher has seen
          signal: SIGKILL          # SIGKILL (default) | SIGTERM | SIGINT
        - inject: /edt/actuator_state          # one of the three loop topics, once each
          parameters: {freeze_from_step: 1000} # inject_node parameters (`edt inject --help`)

Decisions:

- ``respawn`` restarts the controller or the actuator with the same parameter file. The plant
  is never respawned: it holds the simulated world, and a new one would restart it at t = 0;
  a plant that exits always ends the run (exit 3).
- An ``inject`` fault runs an ``edt inject`` process between the topic's publisher (remapped
  to ``<topic>_raw``) and its subscribers. The launcher's observer reads the plant's own state
  (``/edt/tether_state_raw`` when the state is injected: the summary is about the true
  trajectory), and the command and actuator state as their subscribers receive them.
- A kill is scheduled on sim time as the launcher sees it (the newest TetherState); it fires
  once, at the first state at or after ``at_s``.
"""

from __future__ import annotations

import math
import signal
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from edt_tether.contract import (
    NODE_NAMES,
    TETHER_STATE_TOPIC,
    TOPIC_PUBLISHERS,
    relative,
)
from edt_tether.model.errors import ParameterError
from edt_tether.protocol.supervision import POLICIES, RESPAWNABLE  # noqa: F401 - importable here

KILL_SIGNALS = ("SIGKILL", "SIGTERM", "SIGINT")
RAW_SUFFIX = "_raw"
#: The loop topic the launcher's observer reads as its publisher wrote it (``<topic>_raw`` when
#: injected: the summary is about the plant's true state); it reads the others as received.
OBSERVED_AT_PUBLISHER = TETHER_STATE_TOPIC
MAX_RESPAWNS_LIMIT = 100


@dataclass(frozen=True)
class KillFault:
    """Send ``signal`` to ``node`` once the launcher sees a state at sim time >= ``at_s``."""

    node: str
    at_s: float
    signal: str = "SIGKILL"

    def __post_init__(self) -> None:
        if self.node not in NODE_NAMES:
            raise ParameterError(f"kill: node {self.node!r} must be one of {', '.join(NODE_NAMES)}")
        if not (isinstance(self.at_s, (int, float)) and math.isfinite(self.at_s) and self.at_s >= 0.0):
            raise ParameterError(f"kill {self.node}: at_s = {self.at_s!r} must be a finite sim time >= 0 s")
        if self.signal not in KILL_SIGNALS:
            raise ParameterError(f"kill {self.node}: signal {self.signal!r} must be one of "
                                 f"{', '.join(KILL_SIGNALS)}")

    @property
    def signum(self) -> int:
        return int(getattr(signal, self.signal))


@dataclass(frozen=True)
class InjectFault:
    """An ``edt inject`` node on ``topic`` with ``parameters`` (inject_node's names)."""

    topic: str
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # ``/edt/x`` (as in the root namespace) and ``edt/x`` name the same loop topic of the run
        topic = relative(self.topic) if isinstance(self.topic, str) else self.topic
        if topic not in TOPIC_PUBLISHERS:
            raise ParameterError(f"inject: topic {self.topic!r} must be one of "
                                 f"{', '.join('/' + name for name in TOPIC_PUBLISHERS)}")
        object.__setattr__(self, "topic", topic)
        if not isinstance(self.parameters, Mapping):
            raise ParameterError(f"inject {self.topic}: parameters must be a mapping of inject_node "
                                 "parameters")
        fixed = {"input_topic", "output_topic"} & set(self.parameters)
        if fixed:
            raise ParameterError(f"inject {self.topic}: {', '.join(sorted(fixed))} are set by the launcher")

    @property
    def raw_topic(self) -> str:
        return self.topic + RAW_SUFFIX

    @property
    def namespace(self) -> str:
        """A namespace of its own per injector, relative to the run's (the node name stays
        ``inject_node``): ``inject/actuator_state``."""
        return "inject/" + self.topic.removeprefix("edt/")

    @property
    def publisher(self) -> str:
        return TOPIC_PUBLISHERS[self.topic]

    def node_parameters(self, observers: int = 0) -> dict[str, Any]:
        """inject_node's parameters when ``observers`` tools (the launcher's observer, a
        recorder) read every loop topic: all read the injector's output but the observer on
        the state topic, which reads the plant's own (:meth:`LaunchPlan.observed_topic`)."""
        observer_count = observers - 1 if observers and self.topic == OBSERVED_AT_PUBLISHER else observers
        return {"input_topic": self.raw_topic, "output_topic": self.topic, "observer_count": observer_count,
                **self.parameters}


@dataclass(frozen=True)
class LaunchPlan:
    """The ``launch:`` mapping of a scenario file; the defaults are a plain run."""

    on_node_exit: str = "stop"
    max_respawns: int = 3
    parameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    kills: tuple[KillFault, ...] = ()
    injections: tuple[InjectFault, ...] = ()

    def __post_init__(self) -> None:
        if self.on_node_exit not in POLICIES:
            raise ParameterError(f"on_node_exit = {self.on_node_exit!r} must be one of {', '.join(POLICIES)}")
        if not (isinstance(self.max_respawns, int) and 0 <= self.max_respawns <= MAX_RESPAWNS_LIMIT):
            raise ParameterError(f"max_respawns = {self.max_respawns!r} must be an integer in "
                                 f"[0, {MAX_RESPAWNS_LIMIT}]")
        unknown = set(self.parameters) - set(NODE_NAMES)
        if unknown:
            raise ParameterError(f"parameters: unknown node(s) {', '.join(sorted(unknown))}; "
                                 f"nodes are {', '.join(NODE_NAMES)}")
        for node_name, values in self.parameters.items():
            if not isinstance(values, Mapping):
                raise ParameterError(f"parameters.{node_name} must be a mapping of parameter names to values")
        topics = [fault.topic for fault in self.injections]
        twice = sorted({topic for topic in topics if topics.count(topic) > 1})
        if twice:
            raise ParameterError(f"inject: one injector per topic; {', '.join('/' + t for t in twice)} "
                                 "given more than once")

    @property
    def faulty(self) -> bool:
        """Whether the run is expected to lose steps (kills, injections or respawns)."""
        return bool(self.kills or self.injections or self.on_node_exit == "respawn")

    def remaps(self, node_name: str) -> list[str]:
        """``-r`` arguments of ``node_name``: its injected topic goes to the injector."""
        args: list[str] = []
        for fault in self.injections:
            if fault.publisher == node_name:
                args += ["-r", f"{fault.topic}:={fault.raw_topic}"]
        return args

    def observer_count(self, node_name: str, observers: int) -> int:
        """``observer_count`` of ``node_name`` when ``observers`` tools (the launcher's observer,
        a recorder) read every loop topic: its output writer's readers besides the loop's own.
        An injected output goes to the injector, which the recorder reads too but the observer
        does not, except on :data:`OBSERVED_AT_PUBLISHER`."""
        injected = [f.topic for f in self.injections if f.publisher == node_name]
        return observers - 1 if injected and injected[0] != OBSERVED_AT_PUBLISHER else observers

    def observed_topic(self, topic: str) -> str:
        """Where the observer reads ``topic``: the plant's own state, the others as received."""
        topic = relative(topic)
        if topic == OBSERVED_AT_PUBLISHER and any(f.topic == topic for f in self.injections):
            return topic + RAW_SUFFIX
        return topic


def parse_kill(text: str) -> KillFault:
    """``NODE@SIM_TIME[:SIGNAL]`` (``edt launch --kill``), e.g. ``controller_node@10000``."""
    node, sep, rest = text.partition("@")
    if not sep:
        raise ParameterError(f"--kill {text!r}: expected NODE@SIM_TIME[:SIGNAL]")
    at_text, _, sig = rest.partition(":")
    try:
        at_s = float(at_text)
    except ValueError:
        raise ParameterError(f"--kill {text!r}: sim time {at_text!r} is not a number") from None
    return KillFault(node, at_s, sig or "SIGKILL")


def plan_from_dict(values: Any) -> LaunchPlan:
    """The plan of a ``launch:`` mapping (None: the default plan); errors name the key."""
    if values is None:
        return LaunchPlan()
    if not isinstance(values, Mapping):
        raise ParameterError("launch: must be a mapping (on_node_exit, max_respawns, parameters, faults)")
    known = {"on_node_exit", "max_respawns", "parameters", "faults"}
    unknown = set(values) - known
    if unknown:
        raise ParameterError(f"launch: unknown key(s) {', '.join(sorted(unknown))}; known: "
                             f"{', '.join(sorted(known))}")
    faults = values.get("faults") or []
    if not isinstance(faults, Sequence) or isinstance(faults, str):
        raise ParameterError("launch.faults must be a list")
    kills: list[KillFault] = []
    injections: list[InjectFault] = []
    for index, fault in enumerate(faults):
        where = f"launch.faults[{index}]"
        if not isinstance(fault, Mapping) or len({"kill", "inject"} & set(fault)) != 1:
            raise ParameterError(f"{where}: must be a mapping with exactly one of 'kill' or 'inject'")
        try:
            if "kill" in fault:
                extra = set(fault) - {"kill", "at_s", "signal"}
                if extra or "at_s" not in fault:
                    raise ParameterError("a kill takes 'kill', 'at_s' and optionally 'signal'")
                kills.append(KillFault(fault["kill"], fault["at_s"], fault.get("signal", "SIGKILL")))
            else:
                extra = set(fault) - {"inject", "parameters"}
                if extra:
                    raise ParameterError("an inject takes 'inject' and 'parameters'")
                injections.append(InjectFault(fault["inject"], dict(fault.get("parameters") or {})))
        except ParameterError as error:
            raise ParameterError(f"{where}: {error}") from None
    parameters = values.get("parameters") or {}
    if not isinstance(parameters, Mapping):
        raise ParameterError("launch.parameters must be a mapping of node names to parameter mappings")
    return LaunchPlan(on_node_exit=values.get("on_node_exit", "stop"),
                      max_respawns=values.get("max_respawns", 3), parameters=dict(parameters),
                      kills=tuple(kills), injections=tuple(injections))
