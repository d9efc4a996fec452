"""A node's first answer waits for the loop's next node only, never for observers (issue 12).

A DDS writer sends a sample only to the readers it has matched; a reader matched later gets
the earlier samples only through the transient-local history, which Fast DDS does not deliver
reliably. So the controller and the actuator hold their first sample in their join gate until
their writer has matched the loop's next node. Observers (the launcher, a recorder, an echo)
are the lifecycle manager's business: ``edt launch`` activates the nodes only once every
writer has matched its observers (``loop_readers`` on /diagnostics); a node never counts them,
so an extra or missing observer can neither block nor delay the loop.

The controller runs alone (autostart): the test is the plant (states out) and the actuator
(one command reader, created after state 0 was sent). State 0 stays unanswered while the
writer has no reader; the reader's match releases it; a second reader (an observer) changes
nothing.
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


def test_controller_answers_state_zero_once_its_next_node_is_matched(ros) -> None:
    controller = ros.processes.start_node(NODE)
    loop = _Loop(ros, record_commands=False)
    wait_until(lambda: loop.publisher.get_subscription_count() >= 1 and loop.statuses, START_TIMEOUT_S,
               "the controller's subscription and /diagnostics", ros.processes)
    state = loop.state(0)
    loop.publisher.publish(state)
    time.sleep(UNANSWERED_FOR_S)
    wait_until(lambda: "holding step 0 for" in controller.stderr(), 5.0, "the log line of the hold",
               ros.processes)
    assert (f"{RESISTANCE_COMMAND_TOPIC} has matched 0 of its 1 readers (the loop's next node); "
            "the node answers once it has matched") in controller.stderr()

    loop.record_commands()
    wait_until(lambda: loop.commands, 10.0, "the command of step 0 at the next node", ros.processes)
    assert [c.step for c in loop.commands] == [0]
    loop.sent.append(state)
    assert loop.commands[0].res_u_ohm == loop.law(0)
    # An observer joining now changes nothing: the next state is answered at once.
    observed: list[Any] = []
    loop.probe.node.create_subscription(ResistanceCommand, RESISTANCE_COMMAND_TOPIC, observed.append,
                                        OBSERVER_QOS)
    assert loop.send(1).step == 1
    assert "holding step 1" not in controller.stderr()
