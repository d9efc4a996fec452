# Control resistance commanded by the controller to the actuator once per control step.

# Stamp: simulation time of the state the command was computed from [s, ns]
std_msgs/Header header

# Commanded control resistance [ohm]
float64 res_u_ohm

# Control modes [enum]
uint8 MODE_HOLD=0
uint8 MODE_LINEAR=1
uint8 MODE_FEEDBACK_LINEARIZATION=2
uint8 MODE_HYBRID_LINEAR=3
# One of the MODE_* constants above: the law that produced res_u_ohm [enum]
uint8 mode

# Reference radial position x_Ad of A relative to B [m]
float64 x_ref_m
# Time derivative of the reference radial position [m/s]
float64 x_ref_dot_m_s

# Lockstep step index of the TetherState this command answers [count]
uint32 step
