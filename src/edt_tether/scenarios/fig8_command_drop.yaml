# The paper's Fig. 8 maneuver with 10 % of the controller's commands dropped by an edt inject
# node on /edt/resistance_command (seeded: the same commands every run) (issue 5).
# Meant for realtime mode, where a lost command only means the resistor holds for one period:
#   edt launch launch_scripts/fig8_command_drop.yaml --mode realtime
# In lockstep every dropped command costs one lockstep_timeout_s, so this file shortens it to
# 0.05 s wall for that mode.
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
  parameters:
    plant_node:
      lockstep_timeout_s: 0.05
  faults:
    - inject: /edt/resistance_command
      parameters:
        drop_fraction: 0.1
        seed: 7
