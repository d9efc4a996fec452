"""edt launch's lifecycle manager (tools/lifecycle.BringUp) against scripted nodes, without ROS:
a node that is only slow to answer gets a transition twice and its refusal of the second is not
taken for a refusal; a real refusal still ends the bring-up with the node's reason."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from edt_tether.tools import lifecycle
from edt_tether.tools.lifecycle import BringUp, BringUpError


class Future:
    def __init__(self, result=None, done: bool = True) -> None:
        self._result, self._done = result, done

    def done(self) -> bool:
        return self._done

    def result(self):
        return self._result


class ScriptedClients:
    """Each node answers from its script: a list of futures per kind, taken in order."""

    def __init__(self, scripts: dict[str, dict[str, list[Future]]]) -> None:
        self.scripts = scripts
        self.sent: list[tuple[str, str]] = []

    def ready(self, name: str) -> bool:
        return True

    def forget(self, name: str, future) -> None:
        pass

    def request(self, name: str, transition: str) -> Future:
        self.sent.append((name, transition))
        return self.scripts[name]["change"].pop(0)

    def state(self, name: str) -> Future:
        self.sent.append((name, "get_state"))
        return self.scripts[name]["state"].pop(0)


def change(success: bool) -> Future:
    return Future(SimpleNamespace(success=success))


def state(label: str) -> Future:
    return Future(SimpleNamespace(current_state=SimpleNamespace(label=label)))


def _bring_up(clients: ScriptedClients, errors=dict) -> BringUp:
    return BringUp(clients, ["plant_node"], lambda: {"plant_node": {"loop_readers": "1"}}, {"plant_node": 1},
                   errors=errors)


def test_a_slow_node_gets_activate_twice_and_its_refusal_of_the_second_is_not_a_refusal(monkeypatch) -> None:
    monkeypatch.setattr(lifecycle, "RESEND_S", 0.0)
    clients = ScriptedClients({"plant_node": {
        "change": [change(True),                    # configure
                   Future(done=False),              # activate: no answer in RESEND_S
                   change(False)],                  # the resent activate: already active
        "state": [state("inactive"),                # still activating when asked
                  state("active")]}})               # asked again after the refusal
    manager = _bring_up(clients)
    for _ in range(10):
        if manager.poll():
            break
    assert manager.done
    assert clients.sent == [("plant_node", "configure"), ("plant_node", "activate"),
                            ("plant_node", "get_state"), ("plant_node", "activate"),
                            ("plant_node", "get_state")]


def test_a_real_refusal_ends_the_bring_up_with_the_nodes_reason() -> None:
    clients = ScriptedClients({"plant_node": {"change": [change(False)], "state": [state("unconfigured")]}})
    manager = _bring_up(clients, errors=lambda: {"plant_node": "quadrant = 5 is not one of 3, 4"})
    reason = r"^plant_node refused to configure: quadrant = 5 is not one of 3, 4$"
    with pytest.raises(BringUpError, match=reason):
        for _ in range(10):
            manager.poll()
    assert clients.sent == [("plant_node", "configure"), ("plant_node", "get_state")]
