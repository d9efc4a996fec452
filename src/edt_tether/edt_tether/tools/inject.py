"""`edt inject`: a fault-injection node between a loop topic's publisher and its subscribers.

Remap the publisher to another topic and put the injector between, e.g. for the command::

    controller_node --ros-args -r /edt/resistance_command:=/edt/resistance_command_raw
    edt inject --ros-args -p input_topic:=/edt/resistance_command_raw \\
        -p output_topic:=/edt/resistance_command -p drop_fraction:=0.1

Each message read on ``input_topic`` goes through these stages, in this order:

1. **drop**: one draw ``u = random.Random(seed).random()`` per received message, in arrival
   order (a generator of its own, so the other faults do not shift the sequence); the message
   is dropped when ``u < drop_fraction``. With a fixed seed the dropped messages are known in
   advance: ``[random.Random(seed).random() < f for _ in range(n)]``.
2. **freeze** (``freeze_from_step`` >= 0): a message whose ``step`` is at least
   ``freeze_from_step`` carries the float fields of the last message forwarded before the
   freeze began (the first frozen message keeps its own if there was none); header and step
   stay the message's own, so the receiver accepts it as current. On /edt/actuator_state this
   is a stuck potentiometer. Changing ``freeze_from_step`` takes a new snapshot.
3. **noise / bias**: ``field += bias.<field> + gauss(0, noise_std.<field>)`` for each float
   field of the message type whose parameters are not zero, in the order of the .msg file;
   the Gaussian draws come from ``random.Random(seed + 1)``.
4. **delay** (``delay_s`` > 0): held ``delay_s`` on the ``delay_clock`` (``wall``: monotonic
   wall time; ``sim``: the node clock, which follows /clock with ``use_sim_time: true``),
   then republished in arrival order (also when delay_s is lowered while messages are held:
   a message never overtakes an earlier one).

Until the output writer has matched ``1 + observer_count`` readers (the loop's next node and
the observers, as the nodes' first answer waits: :class:`edt_tether.nodes.common.JoinGate`),
every message is queued, then forwarded in order; after that the injector never waits again.
The three loop nodes no longer count observers (the lifecycle manager waits for them before it
activates the loop); the injector is not a managed node, so that wait is still its own
(docs/ros.md, "Launcher supervision and scheduled faults", says why it stays).

The message type is ``message_type`` (one of the three loop messages) or, with ``auto``, the
type the input's publishers announce (:func:`edt_tether.tools.graph.wait_for_publisher`).
QoS: the loop's (reliable, transient-local); the reader keeps a deep history so that the
injector itself loses nothing it was not told to drop.

Counters on /diagnostics (status name ``inject_node``; values ``input_topic`` and
``output_topic`` tell several injectors apart): ``received``, ``dropped``, ``frozen``,
``perturbed``, ``delayed``, ``forwarded``; value ``queued`` (messages held now). Several
injectors run side by side in their own namespaces (``-r __ns:=/drop``): the node name must
stay ``inject_node``, the name its defaults (config/inject.yaml) are filed under.
Parameters are validated like the nodes' (:class:`edt_tether.nodes.params.NodeParameters`):
a bad value is refused naming the parameter and its range (exit 2 at start-up).
"""

from __future__ import annotations

import random
import sys
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

from edt_tether.contract import INJECT_NODE, resolve
from edt_tether.nodes.common import (
    LOOP_PUB_QOS,
    OBSERVER_QOS,
    EdtNode,
    run_node,
)
from edt_tether.nodes.params import (
    DIAGNOSTICS_SPEC,
    OBSERVER_COUNT_SPEC,
    ConfigError,
    NodeParameters,
    ParamSpec,
    parameters_markdown,
)
from edt_tether.tools.graph import GraphError, full_topic_name, message_class, wait_for_publisher

NODE_NAME = INJECT_NODE
#: The loop messages the injector handles (name -> pkg/msg/Type).
MESSAGE_TYPES = {name: f"edt_interfaces/msg/{name}"
                 for name in ("TetherState", "ResistanceCommand", "ActuatorState")}
#: Added to ``seed`` for the noise generator, so that drops and noise are independent streams.
NOISE_SEED_OFFSET = 1
#: Largest |bias| and noise standard deviation, in the field's unit.
PERTURBATION_LIMIT = 1.0e9
#: Longest wait of one spin while nothing is delayed (s).
IDLE_SPIN_S = 0.05

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("input_topic", str, "topic read (the publisher remapped here)", read_only=True),
    ParamSpec("output_topic", str, "topic republished on (the subscribers' topic)", read_only=True),
    ParamSpec("message_type", str, "type of both topics; auto: the input's publishers' type",
              choices=("auto", *MESSAGE_TYPES), read_only=True),
    ParamSpec("discovery_timeout_s", float, "message_type auto: longest wait for a publisher of the "
              "input", "s", 0.1, 3600.0, read_only=True),
    ParamSpec("seed", int, "seed of the drop generator (noise: seed + 1)", low=0, high=2**31 - 1,
              read_only=True),
    ParamSpec("drop_fraction", float, "fraction of the received messages dropped", low=0.0, high=1.0),
    ParamSpec("delay_s", float, "time a message is held before it is republished", "s", 0.0, 3600.0),
    ParamSpec("delay_clock", str, "clock of delay_s: wall (monotonic) or sim (the node clock, /clock "
              "with use_sim_time)", choices=("wall", "sim")),
    ParamSpec("freeze_from_step", int, "-1: off; messages of step >= this carry the float fields of "
              "the last message forwarded before (a stuck sensor or actuator)", low=-1, high=2**32 - 1),
    OBSERVER_COUNT_SPEC,
    DIAGNOSTICS_SPEC,
)


def float_fields(msg_type: type) -> tuple[str, ...]:
    """The float64 fields of a message type, in .msg order."""
    return tuple(name for name, kind in msg_type.get_fields_and_field_types().items() if kind == "double")


def field_specs(fields: Sequence[str]) -> tuple[ParamSpec, ...]:
    """``noise_std.<field>`` and ``bias.<field>`` of each float field."""
    limit = PERTURBATION_LIMIT
    return tuple(spec for name in fields for spec in (
        ParamSpec(f"noise_std.{name}", float, f"standard deviation of the Gaussian noise added to {name} "
                  "(in its unit)", low=0.0, high=limit),
        ParamSpec(f"bias.{name}", float, f"constant added to {name} (in its unit)", low=-limit, high=limit)))


class InjectNode(EdtNode):
    """Reads ``input_topic``, republishes on ``output_topic`` with the configured faults."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self.params = NodeParameters(self, SPECS, self._check, self._apply)
        values = self.params.values
        try:
            # a relative name resolves in the injector's namespace, as any ROS node's would
            names = [resolve(values[key], self.get_namespace()) if not values[key].startswith("/")
                     else values[key] for key in ("input_topic", "output_topic")]
            names = [full_topic_name(name) for name in names]
        except GraphError as error:
            raise ConfigError(f"{NODE_NAME}: invalid parameters at start-up: {error}") from None
        if names[0] == names[1]:
            raise ConfigError(f"{NODE_NAME}: invalid parameters at start-up: input_topic and output_topic "
                              f"are both {names[0]}")
        msg_type = message_class(self._type_name(names[0], values))
        self._fields = float_fields(msg_type)
        self.perturbation = NodeParameters(self, field_specs(self._fields), lambda *_: None,
                                           lambda *_: None)
        self._drop_rng = random.Random(values["seed"])
        self._noise_rng = random.Random(values["seed"] + NOISE_SEED_OFFSET)
        self._last_fields: dict[str, float] | None = None
        self._frozen: dict[str, float] | None = None
        self._queue: deque[tuple[float, Any]] = deque()
        self._readers_matched = False
        self.diagnostics.period_s = values["diagnostics_period_s"]
        self.diagnostics.set(input_topic=names[0], output_topic=names[1], message_type=msg_type.__name__,
                             queued=0)
        self._pub = self.create_publisher(msg_type, names[1], LOOP_PUB_QOS)
        self.create_subscription(msg_type, names[0], self.guard(self._on_message), OBSERVER_QOS)
        self.get_logger().info(f"injecting on {names[0]} -> {names[1]} ({msg_type.__name__})")

    def _type_name(self, input_topic: str, values: dict[str, Any]) -> str:
        if values["message_type"] != "auto":
            return MESSAGE_TYPES[values["message_type"]]
        try:
            info = wait_for_publisher(self, input_topic, values["discovery_timeout_s"])
        except GraphError as error:
            raise ConfigError(f"{NODE_NAME}: message_type auto: {error}") from None
        type_name = info.publishers[0].type_name
        if type_name not in MESSAGE_TYPES.values():
            raise ConfigError(f"{NODE_NAME}: {input_topic} has type {type_name}; the injector handles "
                              f"{', '.join(MESSAGE_TYPES.values())}")
        return type_name

    def _check(self, changes: dict[str, Any], values: dict[str, Any]) -> str | None:
        if values["delay_clock"] == "sim" and not self.get_parameter("use_sim_time").value:
            return "delay_clock = 'sim' needs use_sim_time = true (the node clock follows /clock)"
        return None

    def _apply(self, changes: dict[str, Any], values: dict[str, Any]) -> None:
        self.diagnostics.period_s = values["diagnostics_period_s"]
        if "freeze_from_step" in changes:
            self._frozen = None

    def _now_s(self) -> float:
        if self.params.values["delay_clock"] == "sim":
            return self.get_clock().now().nanoseconds * 1e-9
        return time.monotonic()

    def _on_message(self, msg: Any) -> None:
        values = self.params.values
        self.diagnostics.count("received")
        if self._drop_rng.random() < values["drop_fraction"]:
            self.diagnostics.count("dropped")
            return
        freeze_from = values["freeze_from_step"]
        if 0 <= freeze_from <= msg.step:
            if self._frozen is None:
                self._frozen = self._last_fields or self._snapshot(msg)
            for name, value in self._frozen.items():
                setattr(msg, name, value)
            self.diagnostics.count("frozen")
        else:
            self._last_fields = self._snapshot(msg)
        self._perturb(msg)
        waiting = not self._matched()
        if not waiting:
            self._forward_due()  # what waited for the readers goes first
        if values["delay_s"] > 0.0 or self._queue or waiting:  # behind held ones: the order stays
            self._queue.append((self._now_s() + values["delay_s"], msg))
            if values["delay_s"] > 0.0 or not waiting:
                self.diagnostics.count("delayed")
            self.diagnostics.set(queued=len(self._queue))
            return
        self._forward(msg)

    def _matched(self) -> bool:
        """The output writer has matched its readers (latched: once true, always)."""
        if not self._readers_matched:
            readers = 1 + self.params.values["observer_count"]
            self._readers_matched = self._pub.get_subscription_count() >= readers
        return self._readers_matched

    def _snapshot(self, msg: Any) -> dict[str, float]:
        return {name: getattr(msg, name) for name in self._fields}

    def _perturb(self, msg: Any) -> None:
        values = self.perturbation.values
        changed = False
        for name in self._fields:
            bias, std = values[f"bias.{name}"], values[f"noise_std.{name}"]
            if bias != 0.0 or std != 0.0:
                noise = self._noise_rng.gauss(0.0, std) if std != 0.0 else 0.0
                setattr(msg, name, getattr(msg, name) + bias + noise)
                changed = True
        if changed:
            self.diagnostics.count("perturbed")

    def _forward(self, msg: Any) -> None:
        self._pub.publish(msg)
        self.diagnostics.count("forwarded")

    def spin_timeout_s(self) -> float:
        if not self._queue or not self._readers_matched:
            return IDLE_SPIN_S
        return min(IDLE_SPIN_S, max(0.0, self._queue[0][0] - self._now_s()))

    def _forward_due(self) -> None:
        if self._queue:
            now = self._now_s()
            while self._queue and self._queue[0][0] <= now:
                self._forward(self._queue.popleft()[1])
            self.diagnostics.set(queued=len(self._queue))

    def tick(self) -> None:
        if self._matched():
            self._forward_due()
        super().tick()


def main(argv: list[str] | None = None) -> int:
    """``edt inject [--ros-args ...]``: the node; ``edt inject --help`` lists its parameters."""
    argv = list(sys.argv[1:] if argv is None else argv)
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "-h" in own or "--help" in own:
        print("usage: edt inject --ros-args -p input_topic:=TOPIC -p output_topic:=TOPIC "
              "[-p NAME:=VALUE ...]\n\n" + (__doc__ or "").split("\n\n", 1)[0]
              + "\n\nParameters (noise_std.<field> and bias.<field> for each float field of the "
              "message type):\n\n" + parameters_markdown(NODE_NAME, SPECS))
        return 0
    return run_node(InjectNode, NODE_NAME, ["edt inject", *argv])


if __name__ == "__main__":
    sys.exit(main())
