# Default parameters of plant_node (docs/ros.md has the table with ranges).
# Defaults: the paper's Fig. 8 maneuver (start at the Res_u = 10 ohm equilibrium, quadrant 3).
plant_node:
  ros__parameters:
    autostart: true                      # configure + activate at start-up (false: wait for a lifecycle manager, as edt launch)
    run_plan: ""                         # edt launch's JSON run plan (equilibria, schedule); empty: solve here
    mode: lockstep                       # lockstep | realtime
    real_time_factor: 1000.0             # realtime mode: sim seconds per wall second
    duration_s: 60000.0                  # 30,000 s maneuver + 30,000 s settle [s]
    control_period_s: 10.0               # sim time between states [s]
    substep_s: 5.0                       # RK4 substep [s]
    from_res_u_ohm: 10.0                 # Res_u of the start equilibrium [ohm]
    quadrant: 3                          # quadrant of the start equilibrium
    initial_offset_m: [0.0, 0.0]         # (dx, dy) of A from the start equilibrium [m]
    start_delay_s: 0.5                   # wall time from 'all matched' to the first step [s]
    clock_max_rate_hz: 100.0             # at most this many /clock per wall second (0: every step) [Hz]
    viewer_max_rate_hz: -1.0             # viewer topics per wall second (0: every state; -1: lockstep every state, realtime 10) [Hz]
    near_straight_tension_ratio: 0.9     # status NEAR_STRAIGHT above this fraction of yield load
    near_zero_current_a: 1.0e-06         # status NEAR_ZERO_CURRENT below this |I| [A]
    lockstep_timeout_s: 5.0              # lockstep: advance with the last applied value after this wall time [s]
    max_applied_res_u_ohm: 1.0e+06       # larger applied Res_u is refused as out of range [ohm]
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
