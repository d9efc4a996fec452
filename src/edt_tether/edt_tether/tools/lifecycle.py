"""The lifecycle manager of ``edt launch`` and the system tests: standard lifecycle services only.

:class:`BringUp` drives the nodes of a run from *unconfigured* to *active* through
``<node>/change_state`` (lifecycle_msgs/srv/ChangeState), as any ROS 2 lifecycle manager would:

1. wait for every node's ``change_state`` service;
2. configure every node; a refusal ends the bring-up with the node's reason (its ERROR on
   /diagnostics, one line naming the parameter);
3. wait until each node's loop writer has matched the readers the manager expects
   (``loop_readers`` on /diagnostics: the next node plus the manager's own observers), and the
   manager's own subscriptions have their publishers; so that an observer of the manager sees
   step 0. This is the manager's wait, not the nodes': a node never counts readers, and an
   extra ``ros2 topic echo`` or recorder neither blocks nor delays it;
4. activate the controller and the actuator, then the plant (which then steps once its loop
   peers have matched).

It is a poll-driven state machine (:meth:`poll`, called from the owner's spin loop), so the
launcher keeps supervising its processes meanwhile.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from edt_tether.contract import ACTUATOR_NODE, CONTROLLER_NODE, PLANT_NODE, resolve

#: Transition ids of lifecycle_msgs/msg/Transition.
TRANSITIONS = {"configure": 1, "cleanup": 2, "activate": 3, "deactivate": 4, "shutdown": 5}
#: The state a successful transition ends in (lifecycle_msgs/msg/State labels).
TARGET_STATES = {"configure": "inactive", "activate": "active"}
#: Activation order: the plant last, so that its first state finds both others answering.
ACTIVATION_ORDER = (CONTROLLER_NODE, ACTUATOR_NODE, PLANT_NODE)
#: An unanswered request is followed by a get_state after this long (s): rmw_fastrtps drops a
#: response whose reply writer has not matched the client yet (ros2/rmw_fastrtps#390), and a
#: transition must not be sent twice blindly. A node that was only slow (a loaded machine)
#: still gets it twice; it refuses the second, and a refusal counts as one only if the node's
#: state (get_state) is not the transition's target.
RESEND_S = 2.0


class BringUpError(Exception):
    """A node refused a transition; the message names it and its reason."""


class LifecycleClients:
    """ChangeState / GetState clients of ``names`` in ``namespace`` on ``node``."""

    def __init__(self, node: Any, names: Sequence[str], namespace: str = "/") -> None:
        from lifecycle_msgs.srv import ChangeState, GetState

        self._change_type = ChangeState
        self._get_type = GetState
        self.change = {name: node.create_client(ChangeState, resolve(f"{name}/change_state", namespace))
                       for name in names}
        self.get = {name: node.create_client(GetState, resolve(f"{name}/get_state", namespace))
                    for name in names}

    def ready(self, name: str) -> bool:
        return self.change[name].service_is_ready() and self.get[name].service_is_ready()

    def forget(self, name: str, future: Any) -> None:
        """Drop an unanswered request of ``name`` (either client)."""
        for clients in (self.change, self.get):
            try:
                clients[name].remove_pending_request(future)
            except (KeyError, ValueError):
                pass

    def request(self, name: str, transition: str) -> Any:
        """The future of ``transition`` (a key of :data:`TRANSITIONS`) of ``name``."""
        request = self._change_type.Request()
        request.transition.id = TRANSITIONS[transition]
        return self.change[name].call_async(request)

    def state(self, name: str) -> Any:
        """The future of ``name``'s current state (its ``current_state.label``)."""
        return self.get[name].call_async(self._get_type.Request())


class BringUp:
    """Configure, wait for the readers, activate (see the module docstring).

    ``diagnostics()`` returns the newest /diagnostics values by node name (as the launcher's
    observer keeps them); ``expected_readers`` is how many readers each node's loop writer must
    have matched before the activation; ``observers_matched()`` whether the manager's own
    subscriptions have their publishers.
    """

    def __init__(self, clients: LifecycleClients, names: Sequence[str],
                 diagnostics: Callable[[], Mapping[str, Mapping[str, str]]],
                 expected_readers: Mapping[str, int],
                 observers_matched: Callable[[], bool] = lambda: True,
                 errors: Callable[[], Mapping[str, str]] = dict) -> None:
        self.clients = clients
        self.names = tuple(names)
        self.diagnostics = diagnostics
        self.expected_readers = dict(expected_readers)
        self.observers_matched = observers_matched
        self.errors = errors
        self.stage = "services"
        #: name -> [kind ("change" | "state"), future, wall time sent]
        self._futures: dict[str, list[Any]] = {}
        self._transition = ""
        self._order = [name for name in ACTIVATION_ORDER if name in self.names]
        #: Wall time each stage was reached (monotonic).
        self.times: dict[str, float] = {"services": time.monotonic()}

    @property
    def done(self) -> bool:
        return self.stage == "active"

    def waiting_for(self) -> str:
        """What the bring-up waits for, for a timeout message."""
        if self.stage == "services":
            return "lifecycle services of " + ", ".join(n for n in self.names if not self.clients.ready(n))
        if self.stage == "readers":
            return "loop writers matching their readers: " + ", ".join(
                f"{name} {self._readers(name)}/{self.expected_readers.get(name, 1)}" for name in self.names)
        return f"{self.stage} of " + ", ".join(self._futures)

    def _readers(self, name: str) -> int:
        try:
            return int(self.diagnostics().get(name, {}).get("loop_readers", "0"))
        except ValueError:
            return 0

    def _send(self, names: Sequence[str], transition: str) -> None:
        self._transition = transition
        now = time.monotonic()
        self._futures = {name: ["change", self.clients.request(name, transition), now] for name in names}

    def _finished(self) -> bool:
        """Whether every node has made the pending transition; raises on a refusal."""
        transition = self._transition
        now = time.monotonic()
        for name, entry in list(self._futures.items()):
            kind, future, sent = entry
            if not future.done():
                if now - sent >= RESEND_S:  # lost request or response: ask where the node is
                    self.clients.forget(name, future)
                    self._futures[name] = ["state", self.clients.state(name), now]
                continue
            response = future.result()
            if kind == "change":
                if response is None or not response.success:
                    # a refusal, or a resent transition the first request already made (the
                    # node was only slow to answer): the node's state tells which
                    self._futures[name] = ["verify", self.clients.state(name), now]
                    continue
                del self._futures[name]
            elif response is not None and response.current_state.label == TARGET_STATES[transition]:
                del self._futures[name]
            elif kind == "state" and response is not None and response.current_state.label in (
                    "unconfigured", "inactive"):
                self._futures[name] = ["change", self.clients.request(name, transition), now]
            else:
                raise BringUpError(self._refusal(name, transition, self.errors().get(name, "")))
        return not self._futures

    def _refusal(self, name: str, transition: str, reason: str) -> str:
        return f"{name} refused to {transition}" + (f": {reason}" if reason else "")

    def poll(self) -> bool:
        """Advance as far as possible now; True once every node is active."""
        if self.stage == "services" and all(self.clients.ready(name) for name in self.names):
            self._send(self.names, "configure")
            self._enter("configuring")
        if self.stage == "configuring" and self._finished():
            self._enter("readers")
        if self.stage == "readers" and self.observers_matched() and all(
                self._readers(name) >= self.expected_readers.get(name, 1) for name in self.names):
            self._enter("activating")
        while self.stage == "activating":
            if self._futures and not self._finished():
                break
            if not self._order:
                self._enter("active")
                break
            self._send([self._order.pop(0)], "activate")
        return self.done

    def _enter(self, stage: str) -> None:
        self.stage = stage
        self.times[stage] = time.monotonic()
