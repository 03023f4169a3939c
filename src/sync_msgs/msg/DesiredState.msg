# Desired motion and coupling of one agent at one sample time, published by the planner ahead of
# sim time; agents buffer these by stamp. Arrays have the agent's number of DOF m; the coupling
# c_i is diagonal here (one coefficient per DOF, the book's c_i = A_i^-1 for diagonal A_i).

# stamp = sim time the sample is for; frame_id unused.
std_msgs/Header header
uint32 agent
# Desired position x_i^d, velocity and acceleration (state units, per s, per s^2).
float64[] x
float64[] x_dot
float64[] x_ddot
# Coupling coefficient c_i(t) = A_i(t)^-1 (2.2) and its first two time derivatives (per s, per s^2).
float64[] c
float64[] c_dot
float64[] c_ddot
# Agents abandoned by the planner as of this step (1-based; Ch.8 Remark 8.3): neighbours use
# w = w' = 0 for them, and an abandoned agent commands no effort. It travels with the step so that
# every agent applies an abandonment from the same step.
uint32[] abandoned
