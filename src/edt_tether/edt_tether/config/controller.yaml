# Default parameters of controller_node (docs/ros.md has the table with ranges).
# Defaults: the paper's Fig. 8 maneuver (feedback linearization, 10 -> 50 ohm, quadrant 3).
controller_node:
  ros__parameters:
    autostart: true                      # configure + activate at start-up (false: wait for a lifecycle manager, as edt launch)
    run_plan: ""                         # edt launch's JSON run plan (equilibria, schedule); empty: solve here
    use_sim_time: true
    controller: fl                       # linear | fl | hybrid | scheduled
    from_res_u_ohm: 10.0                 # Res_u of the start equilibrium [ohm]
    quadrant: 3                          # quadrant of the start equilibrium
    to_res_u_ohm: 50.0                   # Res_u of the target equilibrium [ohm]
    to_quadrant: 0                       # 0: same as quadrant; 3 or 4
    maneuver_time_s: 30000.0             # duration of the reference x_Ad(t) [s]
    poles_per_s: [-0.0025, -0.002, -0.0015, -0.001]  # linear law, Sec. IV [1/s]
    linear_gain: poles                   # poles (placed at poles_per_s) | designed (LQR, docs/control.md)
    k1_per_s: 0.01                       # K1 of Eq. (32) [1/s]
    k2_per_s2: 2.5e-05                   # K2 of Eq. (32) [1/s^2]
    implicit_fl: true                    # solve Eq. (33) exactly
    switch_radius_m: 500.0               # hybrid switching ball [m]
    schedule_margin: 0.5                 # scheduled: switch inside this fraction of the verified ball
    divergence_error_m: 3000.0           # stop beyond initial distance + this [m]
    convergence_x_tolerance_m: 1.0       # Maneuver goal success: |x - x*| [m]
    convergence_y_bound_m: 1000.0        # Maneuver goal success: |y - y*| [m]
    control_period_s: 10.0               # t_k = k * period [s]
    max_step_jump: 1000000               # largest accepted gap between state steps
    feedback_every_steps: 100            # Maneuver feedback every this many states
    goal_settle_time_s: 30000.0          # goal ends this long after the reference ends [s]
    hold_on_invalid_status: true         # NEAR_STRAIGHT / NEAR_ZERO_CURRENT / FAULT state: hold the last command
    max_hold_time_s: 600.0               # a longer hold raises ERROR (0: never) [s sim]
    actuator_mismatch_ohm: 1.0           # |commanded - applied| beyond this is a mismatch [ohm]
    actuator_mismatch_time_s: 300.0      # a mismatch this long is ERROR (0: check off) [s sim]
    join_settle_s: 0.2                   # [s] wall: hold the first samples, answer the newest
    diagnostics_period_s: 1.0            # [s] wall time
    # Physical parameters of the tether system (read-only; defaults: the paper, Sec. III and Appendix)
    tether:
      orbit_radius_m: 7671000.0          # R0 of B's circular equatorial orbit [m]
      tether_length_m: 5000.0            # unstretched length L [m]
      tether_radius_m: 0.001             # radius of the aluminium cross section [m]
      youngs_modulus_pa: 70000000000.0   # E, Eq. (2) [Pa]
      resistivity_ohm_m: 2.74e-08        # aluminium [ohm m]
      yield_strength_pa: 35000000.0      # tension limit of the model: yield stress x area [Pa]
      subsatellite_mass_kg: 30.0         # m_A [kg]
      gm_m3_s2: 398600441800000.0        # GM [m^3/s^2]
      field_surface_tesla: 3.0119614287204942e-05  # IGRF-2000 dipole sqrt(g10^2+g11^2+h11^2) [T]
      field_reference_radius_m: 6371200.0  # IGRF reference radius [m]
      include_quadratic_emf: true        # both terms of Eq. (14)
      min_current_a: 1.0e-07             # below this |I| the model reports zero current [A]
      max_current_a: 0.0                 # plasma contactor's current limit (0: no limit) [A]
