# The paper's Fig. 8 maneuver: feedback linearization from the Res_u = 10 ohm equilibrium to the
# Res_u = 50 ohm equilibrium in quadrant 3 over 30,000 s, then 30,000 s to settle.
# Keys are those of edt_tether.scenario.Scenario (Scenario.from_dict); omitted keys keep their
# defaults. Run with: edt launch launch_scripts/fig8.yaml [--mode lockstep|realtime]
controller: fl
from_res_u_ohm: 10.0
to_res_u_ohm: 50.0
quadrant: 3
maneuver_time_s: 30000.0
duration_s: 60000.0
control_period_s: 10.0
substep_s: 5.0
actuator: ideal
