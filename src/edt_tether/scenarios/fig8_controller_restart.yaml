# The paper's Fig. 8 maneuver (10 -> 50 ohm, quadrant 3, fl, 30,000 s + 30,000 s settle) with the
# controller killed (SIGKILL) at t = 10,000 s and respawned by the launcher (issue 5).
# While it is away the plant advances one step per lockstep_timeout_s (0.5 s wall) with the last
# applied resistance; the respawned controller re-acquires the state and flies the rest of the
# same maneuver (its reference x_Ad(t) is a function of sim time from the same parameters).
# Run with: edt launch launch_scripts/fig8_controller_restart.yaml --record run.mcap
controller: fl
from_res_u_ohm: 10.0
to_res_u_ohm: 50.0
quadrant: 3
maneuver_time_s: 30000.0
duration_s: 60000.0
control_period_s: 10.0
substep_s: 5.0
actuator: ideal
launch:
  on_node_exit: respawn
  max_respawns: 3
  parameters:
    plant_node:
      lockstep_timeout_s: 0.5
  faults:
    - kill: controller_node
      at_s: 10000.0
      signal: SIGKILL
