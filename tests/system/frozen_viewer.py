"""A viewer that freezes itself (SIGSTOP) on its first Marker: the stand-in of a reader whose
process stalls (a recorder's fsync on a loaded disk, a process short of CPU).

``python frozen_viewer.py TOPIC QUIET_S``: subscribes to the Marker ``TOPIC`` (reliable,
volatile, keep-last 100000, the recorder's depth), prints ``subscribed``, stops itself at the
first Marker and, once continued (SIGCONT, from the test), takes what arrives until nothing has
for ``QUIET_S`` s. Then it prints the received stamps (ns) as one JSON list and exits 0.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import Marker

#: Longest wait for the first Marker (s).
FIRST_MARKER_TIMEOUT_S = 60.0


def main() -> int:
    topic, quiet_s = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("frozen_viewer")
    stamps: list[int] = []

    def on_marker(marker: Marker) -> None:
        stamps.append(marker.header.stamp.sec * 1_000_000_000 + marker.header.stamp.nanosec)
        if len(stamps) == 1:
            os.kill(os.getpid(), signal.SIGSTOP)

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100_000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    node.create_subscription(Marker, topic, on_marker, qos)
    print("subscribed", flush=True)
    started = last_message = time.monotonic()
    while not stamps and time.monotonic() - started < FIRST_MARKER_TIMEOUT_S:
        rclpy.spin_once(node, timeout_sec=0.05)
    last_message = time.monotonic()
    while stamps and time.monotonic() - last_message < quiet_s:
        count = len(stamps)
        rclpy.spin_once(node, timeout_sec=0.05)
        if len(stamps) != count:
            last_message = time.monotonic()
    print(json.dumps(stamps), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
