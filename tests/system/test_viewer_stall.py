"""A viewer that stalls gets every view again once it runs: the plant's viewer writers keep the
loop writers' history (nodes/standard_messages.py), so a reader that misses states while its
process is stopped is resent them, as on the loop topics.

CI lost 7 of 201 PointStamped of an ``edt launch --record`` run when the launcher's process
stalled; the stall here is a SIGSTOP from the first Marker to the loop's last state.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

from edt_tether.contract import LOOP_WRITER_DEPTH, TETHER_MARKER_TOPIC
from edt_tether.scenario import Scenario
from edt_tether.tools.processes import stopped_processes
from system_harness import start_loop, wait_for_step, wait_until

#: 8,990 s of the Fig. 8 start: 900 lockstep states, fewer than the writers keep.
SCENARIO = Scenario(maneuver_time_s=30000.0, duration_s=8990.0)
FINAL_STEP = 899
#: The viewer ends when nothing has arrived for this long after SIGCONT (s): several of the
#: writers' heartbeat periods, after which a reader's missed samples are resent.
QUIET_S = 5.0
#: At least this many states must pass while the viewer is stopped: far beyond what the
#: shared-memory port queue buffers (a keep-last 10 writer lost most of 800).
MIN_STALLED_STATES = 450


def test_a_stopped_viewer_receives_every_marker_once_continued(ros) -> None:
    assert FINAL_STEP + 1 < LOOP_WRITER_DEPTH
    viewer = ros.processes.start("frozen_viewer", [sys.executable, str(Path(__file__).with_name(
        "frozen_viewer.py")), "/" + TETHER_MARKER_TOPIC, str(QUIET_S)])
    wait_until(lambda: "subscribed" in viewer.stdout_path.read_text(), 30.0, "the viewer's subscription",
               ros.processes)
    loop = start_loop(ros, SCENARIO)
    wait_until(lambda: stopped_processes([viewer]) == [viewer], 30.0, "the viewer's first Marker",
               ros.processes)
    wait_for_step(loop.states, FINAL_STEP, "the last state", ros.processes, timeout_s=120.0)
    assert stopped_processes([viewer]) == [viewer]  # the whole run after its first Marker went by
    os.kill(viewer.popen.pid, signal.SIGCONT)
    assert viewer.popen.wait(timeout=60.0) == 0, viewer.stderr()
    received = json.loads(viewer.stdout_path.read_text().splitlines()[-1])
    sent = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in loop.states]
    assert len(sent) == FINAL_STEP + 1
    assert received[0] in sent
    first = sent.index(received[0])
    assert FINAL_STEP - first >= MIN_STALLED_STATES
    assert received == sent[first:]
