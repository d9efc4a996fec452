# State of the control-resistance actuator (potentiometer) once per control step.
# The plant integrates with res_u_applied_ohm, not with the command.

# Stamp: simulation time at which res_u_applied_ohm takes effect [s, ns]
std_msgs/Header header

# Last accepted commanded control resistance [ohm]
float64 res_u_commanded_ohm
# Control resistance actually applied to the circuit [ohm]
float64 res_u_applied_ohm
# True when the applied value was clipped to the actuator range [bool]
bool range_limited
# True when the applied value was clipped by the actuator slew-rate limit [bool]
bool rate_limited

# Lockstep step index this actuator state belongs to [count]
uint32 step

# Fault codes [enum]
uint8 FAULT_NONE=0
uint8 FAULT_INVALID_COMMAND=1
uint8 FAULT_WATCHDOG=2
uint8 FAULT_STUCK=3
# One of the FAULT_* constants above [enum]
uint8 fault
# Number of commands rejected since start (NaN, inf, out of range, stale stamp) [count]
uint32 rejected_command_count
