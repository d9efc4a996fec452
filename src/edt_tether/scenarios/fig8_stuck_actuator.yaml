# The paper's Fig. 8 maneuver with the potentiometer stuck from step 1000 (t = 10,000 s): an
# edt inject node on /edt/actuator_state repeats the last applied value from then on, so the
# plant integrates a frozen resistance whatever the controller commands (issue 5).
# Expected: the tracking error grows, the controller's actuator check raises ERROR on
# /diagnostics after actuator_mismatch_time_s (300 s) of mismatch, and the launcher ends the run
# as failed (exit 1) with that sentence; no process crashes.
# Run with: edt launch launch_scripts/fig8_stuck_actuator.yaml --record stuck.mcap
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
  faults:
    - inject: /edt/actuator_state
      parameters:
        freeze_from_step: 1000
