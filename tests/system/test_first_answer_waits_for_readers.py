"""A node's first answer waits until its writer has matched ``1 + observer_count`` readers.

A DDS writer sends a sample only to the readers it has matched; a reader matched later gets
the earlier samples only through the transient-local history, which Fast DDS does not deliver
reliably. Seen under load (2 cores, one busy): the controller's writer matched the launcher's
reader 2.2 s after the actuator's, and none of the 172 commands of that time ever reached the
launcher (``edt launch`` then reported 2001 missing steps). So the controller and the actuator
hold their first sample in their join gate until every expected reader is matched.

The controller runs alone with ``observer_count`` 1: the test is the plant (states out) and
holds one command reader. State 0 stays unanswered while that is the writer's only reader; a
second reader (the "observer") releases the command, which both readers receive.
"""

from __future__ import annotations

import time
from typing import Any

from edt_interfaces.msg import ResistanceCommand
from edt_tether.nodes.common import OBSERVER_QOS, RESISTANCE_COMMAND_TOPIC, EdtNode
from system_harness import START_TIMEOUT_S, wait_until
from test_controller_hold import NODE, _Loop

#: Longer than the join window (0.2 s) and than the wait before the node says why it holds.
UNANSWERED_FOR_S = EdtNode.WAIT_LOG_AFTER_S + 1.0


def test_controller_answers_state_zero_only_once_its_writer_has_every_reader(ros) -> None:
    controller = ros.processes.start_node(NODE, extra=("-p", "observer_count:=1"))
    loop = _Loop(ros)
    wait_until(lambda: loop.publisher.get_subscription_count() >= 1 and loop.statuses, START_TIMEOUT_S,
               "the controller's subscription and /diagnostics", ros.processes)
    state = loop.state(0)
    loop.publisher.publish(state)
    time.sleep(UNANSWERED_FOR_S)
    assert loop.commands == [], "the controller answered with one of its two readers matched"
    wait_until(lambda: "holding step 0 for" in controller.stderr(), 5.0, "the log line of the hold",
               ros.processes)
    assert (f"{RESISTANCE_COMMAND_TOPIC} has matched 1 of its 2 readers (observer_count + 1); "
            "the node answers once every one has matched") in controller.stderr()

    observed: list[Any] = []
    loop.probe.node.create_subscription(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, observed.append,
                                        OBSERVER_QOS)
    wait_until(lambda: loop.commands and observed, 10.0, "the command of step 0 at both readers",
               ros.processes)
    assert [c.step for c in loop.commands] == [c.step for c in observed] == [0]
    loop.sent.append(state)
    assert loop.commands[0].res_u_ohm == observed[0].res_u_ohm == loop.law(0)
    # Released once: the next state is answered at once, with no new hold.
    assert loop.send(1).step == 1
    assert "holding step 1" not in controller.stderr()
