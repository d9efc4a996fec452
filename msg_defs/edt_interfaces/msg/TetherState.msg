# State of the electrodynamic tether system published by the plant once per control step.
# Positions and velocities are those of subsatellite A relative to subsatellite B in the
# orbital frame: x along the radial unit vector e_r, y along the along-track unit vector e_theta.

# Stamp: simulation time (the /clock the plant publishes), not wall-clock time [s, ns]
std_msgs/Header header

# Radial position of A relative to B [m]
float64 x_m
# Along-track position of A relative to B [m]
float64 y_m
# Radial velocity of A relative to B [m/s]
float64 x_dot_m_s
# Along-track velocity of A relative to B [m/s]
float64 y_dot_m_s

# Tether tension [N]
float64 tension_n
# Current flowing in the tether [A]
float64 current_a
# Motional electromotive force induced along the tether [V]
float64 emf_v
# Half-angle of the circular arc the tether forms [rad]
float64 alpha_rad
# Radius of curvature of the tether arc [m]
float64 radius_of_curvature_m
# Total circuit resistance (tether plus control resistance) [ohm]
float64 res_total_ohm
# Control resistance the plant integrated with over the step just completed [ohm]
float64 res_u_ohm

# Lockstep step index this state belongs to [count]
uint32 step

# Status codes [enum]
uint8 STATUS_OK=0
uint8 STATUS_NEAR_STRAIGHT=1
uint8 STATUS_NEAR_ZERO_CURRENT=2
uint8 STATUS_FAULT=3
# One of the STATUS_* constants above [enum]
uint8 status
# Human-readable explanation of a non-OK status; empty when status is STATUS_OK [text]
string status_message
