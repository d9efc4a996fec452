"""Lockstep tolerates a lost actuator state: the plant advances after lockstep_timeout_s, counts it."""

from __future__ import annotations

from edt_interfaces.msg import ActuatorState
from edt_tether.model.plant import TetherPlant
from edt_tether.scenario import Scenario, build
from system_harness import START_TIMEOUT_S, stand_in_for_plant_peers, wait_until

TIMEOUT_S = 0.3
#: Three periods after step 0: states 1, 2, 3 come from timeouts only.
DURATION_S = 30.0


def test_plant_advances_with_the_last_applied_value_when_the_actuator_is_silent(ros) -> None:
    probe = ros.probe()
    # The probe is the rest of the loop; it answers step 0 only, then stays silent.
    states, actuator = stand_in_for_plant_peers(probe)
    diagnostics = probe.watch_diagnostics()
    ros.processes.start_node("plant_node", extra=(
        "-p", f"lockstep_timeout_s:={TIMEOUT_S}", "-p", f"duration_s:={DURATION_S}",
        "-p", "diagnostics_period_s:=0.05"))
    wait_until(lambda: len(states) >= 1, START_TIMEOUT_S, "the plant's state 0", ros.processes)
    applied_ohm = 25.0
    answer = ActuatorState(res_u_commanded_ohm=applied_ohm, res_u_applied_ohm=applied_ohm, step=0)
    actuator.publish(answer)  # stamp 0 = step 0's sim time

    wait_until(lambda: len(states) >= 4 and diagnostics.get("plant_node", {}).get("phase") == "finished",
               30.0, "states 1-3 and the end of the run", ros.processes)
    assert [m.step for m in states] == [0, 1, 2, 3]
    # steps 1 and 2 had no answer: each period integrated with step 0's 25 ohm
    assert [m.res_u_ohm for m in states[1:]] == [applied_ohm] * 3
    status = diagnostics["plant_node"]
    assert status["lockstep_timeouts"] == "3" and status["late_steps"] == "2"
    assert "no actuator state for step 3" in status["last_error"]
    # same trajectory as an offline run holding Res_u = 25 ohm from the 10 ohm equilibrium
    setup = build(Scenario(controller="linear", duration_s=DURATION_S))
    held = simulate_held(setup, applied_ohm)
    for message, expected in zip(states, held, strict=True):
        assert (message.x_m, message.y_m) == expected


def simulate_held(setup, res_u_ohm: float) -> list[tuple[float, float]]:
    """Positions at each period of the plant class under a constant Res_u (no controller)."""
    plant = TetherPlant(setup.model, setup.initial_state, setup.scenario.substep_s)
    positions = [(plant.state[0], plant.state[2])]
    for _ in range(round(DURATION_S / setup.scenario.control_period_s)):
        plant.advance(res_u_ohm + setup.model.inherent_resistance_ohm, setup.scenario.control_period_s)
        positions.append((plant.state[0], plant.state[2]))
    return positions
