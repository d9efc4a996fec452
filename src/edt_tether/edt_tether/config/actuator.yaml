# Default parameters of actuator_node (docs/ros.md has the table with ranges).
# Default: the ideal actuator of the paper, wiper at the start equilibrium's 10 ohm.
actuator_node:
  ros__parameters:
    autostart: true                      # configure + activate at start-up (false: wait for a lifecycle manager, as edt launch)
    use_sim_time: true
    actuator: ideal                      # ideal | potentiometer
    potentiometer:                       # used when actuator is potentiometer
      min_ohm: 0.0                       # [ohm]
      max_ohm: 1000.0                    # [ohm]
      rate_limit_ohm_s: 10.0             # [ohm/s]
      time_constant_s: 1.0               # first-order lag [s]
      quantization_ohm: 0.1              # [ohm]
    from_res_u_ohm: 10.0                 # wiper at start [ohm]
    control_period_s: 10.0               # [s]
    max_command_ohm: 1.0e+06             # larger commands are malformed [ohm]
    max_step_jump: 1000000               # largest accepted gap between command steps
    watchdog_timeout_s: 300.0            # sim time without a command before the safe behaviour (30 periods; 0: off) [s]
    safe_behaviour: hold                 # hold | ramp (to safe_res_u_ohm)
    safe_res_u_ohm: 10.0                 # ramp target: the Fig. 8 start equilibrium's Res_u [ohm]
    join_settle_s: 0.2                   # [s] wall: hold the first samples, answer the newest
    diagnostics_period_s: 1.0            # [s] wall time
