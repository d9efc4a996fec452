# Default parameters of inject_node (`edt inject`): a pass-through that injects faults.
# Every fault is off by default. Run several injectors in different namespaces (-r __ns:=/drop).
inject_node:
  ros__parameters:
    use_sim_time: false
    input_topic: /edt/resistance_command_raw   # read from (remap the publisher's topic here)
    output_topic: /edt/resistance_command      # republished on
    message_type: auto          # auto (from the input's publishers) | TetherState | ResistanceCommand | ActuatorState
    discovery_timeout_s: 30.0   # [s] wall: how long message_type auto waits for a publisher
    seed: 0                     # of the drop and noise generators
    drop_fraction: 0.0          # fraction of messages dropped, [0, 1]
    delay_s: 0.0                # [s] held this long before republishing
    delay_clock: wall           # wall | sim (the node clock; needs use_sim_time: true and /clock)
    freeze_from_step: -1        # -1: off; else messages of step >= this carry the last earlier values
    observer_count: 0           # readers of the output besides the next node, matched before forwarding
    diagnostics_period_s: 1.0   # [s] wall time
    noise_std:                  # Gaussian noise added to a float field [the field's unit]
      x_m: 0.0
      y_m: 0.0
      x_dot_m_s: 0.0
      y_dot_m_s: 0.0
      tension_n: 0.0
      current_a: 0.0
      emf_v: 0.0
      alpha_rad: 0.0
      radius_of_curvature_m: 0.0
      res_total_ohm: 0.0
      res_u_ohm: 0.0
      x_ref_m: 0.0
      x_ref_dot_m_s: 0.0
      res_u_commanded_ohm: 0.0
      res_u_applied_ohm: 0.0
    bias:                       # constant added to a float field [the field's unit]
      x_m: 0.0
      y_m: 0.0
      x_dot_m_s: 0.0
      y_dot_m_s: 0.0
      tension_n: 0.0
      current_a: 0.0
      emf_v: 0.0
      alpha_rad: 0.0
      radius_of_curvature_m: 0.0
      res_total_ohm: 0.0
      res_u_ohm: 0.0
      x_ref_m: 0.0
      x_ref_dot_m_s: 0.0
      res_u_commanded_ohm: 0.0
      res_u_applied_ohm: 0.0
