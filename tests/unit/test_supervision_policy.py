"""The supervision policy of edt launch (protocol/supervision.py, issue 12), without rclpy."""

from __future__ import annotations

import subprocess
import sys

import pytest
from edt_tether.model.errors import ParameterError
from edt_tether.protocol.supervision import (
    RESPAWN_GRACE_S,
    Action,
    ExitVerdict,
    KillSchedule,
    Supervisor,
    stall_timeout_s,
)
from edt_tether.tools.faults import KillFault


def test_the_policy_imports_without_rclpy() -> None:
    code = "import sys, edt_tether.protocol.supervision; print('rclpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


def test_respawn_restarts_the_controller_up_to_the_limit_then_stops() -> None:
    supervisor = Supervisor("respawn", max_respawns=2)
    assert supervisor.node_exited("controller_node", 0, 5.0) == ExitVerdict(Action.RESPAWN, respawn_number=1)
    assert supervisor.node_exited("controller_node", 1, 6.0) == ExitVerdict(Action.RESPAWN, respawn_number=2)
    assert supervisor.node_exited("controller_node", 2, 7.0) == ExitVerdict(Action.STOP,
                                                                            "respawn limit reached")
    # the limit is per node: the actuator has its own count
    assert supervisor.node_exited("actuator_node", 0, 8.0).action is Action.RESPAWN


def test_the_plant_is_never_respawned_and_stop_stops_everyone() -> None:
    assert Supervisor("respawn").node_exited("plant_node", 0, 0.0) == ExitVerdict(
        Action.STOP, "the plant is never respawned")
    assert Supervisor("stop").node_exited("actuator_node", 0, 0.0) == ExitVerdict(
        Action.STOP, "on_node_exit: stop")
    assert Supervisor("respawn", max_respawns=0).node_exited("actuator_node", 0, 0.0).policy == \
        "respawn limit reached"


@pytest.mark.parametrize(("policy", "respawns", "message"), [
    ("restart", 3, "on_node_exit = 'restart' must be one of stop, respawn"),
    ("stop", -1, "max_respawns = -1 must be an integer >= 0"),
    ("stop", 1.5, "max_respawns = 1.5 must be an integer >= 0"),
    ("stop", True, "max_respawns = True must be an integer >= 0"),
])
def test_bad_policy_values_are_refused_naming_the_parameter(policy, respawns, message) -> None:
    with pytest.raises(ParameterError) as raised:
        Supervisor(policy, respawns)
    assert str(raised.value) == message


def test_no_stall_counts_within_the_grace_after_an_exit() -> None:
    supervisor = Supervisor("respawn")
    assert supervisor.watching_stall(0.0)
    supervisor.node_exited("controller_node", 0, 100.0)
    assert not supervisor.watching_stall(100.0 + RESPAWN_GRACE_S - 0.1)
    assert supervisor.watching_stall(100.0 + RESPAWN_GRACE_S)


def test_stall_timeout_is_three_wall_periods_in_slow_realtime() -> None:
    assert stall_timeout_s("lockstep", 10.0, 1.0) == 3.0
    assert stall_timeout_s("realtime", 10.0, 1000.0) == 3.0  # 0.01 s periods: the floor
    assert stall_timeout_s("realtime", 10.0, 2.0) == 15.0


def test_kills_fire_once_each_in_sim_time_order_at_the_first_state_at_or_after_their_time() -> None:
    late, early = KillFault("actuator_node", 20000.0), KillFault("controller_node", 10005.0)
    schedule = KillSchedule([late, early], control_period_s=10.0)
    assert schedule
    assert schedule.due(1000) == []
    assert schedule.due(1001) == [early]  # 10005 s is inside step 1001 (10010 s)
    assert schedule.due(1500) == []
    assert schedule.due(2000) == [late]  # exactly at its step
    assert not schedule and schedule.due(10**6) == []
    # one state far ahead fires every kill it passed, in order
    both = KillSchedule([late, early], control_period_s=10.0)
    assert both.due(5000) == [early, late]
