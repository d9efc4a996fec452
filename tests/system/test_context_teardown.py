"""An in-process rclpy context closed with ``close_context`` is gone at once, not at garbage collection.

``context.try_shutdown()`` alone left the DDS participant alive: its threads, its sockets and,
worse, its readers, which kept matching the writers of the next run on the same domain (the
launcher's observer of one ``run_launch`` slowed the next run in the same process to about
half its rate). Here a second context on the same domain must see the first one's reader
while it is open (the check can see readers) and no reader once it is closed.
"""

from __future__ import annotations

import os
import time

import rclpy
from edt_interfaces.msg import TetherState
from edt_tether.nodes.common import (
    LOOP_PUB_QOS,
    OBSERVER_QOS,
    TETHER_STATE_TOPIC,
    close_context,
    make_executor,
)
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from system_harness import wait_until

#: Time for a stale reader to show up in discovery if it were still there (localhost: ~0.1 s).
DISCOVERY_S = 2.0


def _open(domain_id: int, name: str) -> tuple[Context, Node]:
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    return context, Node(name, context=context, start_parameter_services=False, enable_rosout=False)


def _native_threads() -> int:
    return len(os.listdir("/proc/self/task"))


def test_close_context_removes_the_participant_its_reader_and_its_threads(ros) -> None:
    watcher_context, watcher = _open(ros.domain_id, "teardown_watcher")
    publisher = watcher.create_publisher(TetherState, TETHER_STATE_TOPIC, LOOP_PUB_QOS)
    try:
        threads_before = _native_threads()
        fds_before = len(os.listdir("/proc/self/fd"))
        context, node = _open(ros.domain_id, "teardown_observer")
        node.create_subscription(TetherState, TETHER_STATE_TOPIC, lambda _msg: None, OBSERVER_QOS)
        executor = make_executor(context)
        executor.add_node(node)
        executor.spin_once(timeout_sec=0.05)
        wait_until(lambda: publisher.get_subscription_count() == 1, 10.0, "the observer's reader matched")
        assert _native_threads() > threads_before  # the participant runs threads of its own

        close_context(context, [node], executor)

        assert _native_threads() <= threads_before
        assert len(os.listdir("/proc/self/fd")) <= fds_before
        deadline = time.monotonic() + DISCOVERY_S
        while time.monotonic() < deadline:
            assert publisher.get_subscription_count() == 0, "a reader of the closed context still matches"
            time.sleep(0.05)
    finally:
        close_context(watcher_context, [watcher])
