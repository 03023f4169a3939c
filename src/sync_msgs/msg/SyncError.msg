# What agent i publishes for its two ring neighbours at one control step k (book Ch.2-5).
# Every per-DOF array has the agent's number of degrees of freedom m (1 for a motion axis).
# Units are those of the agent's state: rad for rotary axes and joints, m for Cartesian coupling.

uint8 STATUS_OK = 0
# A neighbour's error was older than the scenario's bound; this agent applied its fault policy.
uint8 STATUS_NEIGHBOUR_STALE = 1
# The planner abandoned this agent (RingStatus); its neighbours treat it as virtual, w = 0.
uint8 STATUS_ABANDONED = 2

# stamp = sim time t_k of the sample this error belongs to; frame_id unused.
std_msgs/Header header
# Ring index i, 1..n.
uint32 agent
# Control step index k (t_k = k * dt); lockstep agents match neighbours' messages by it.
uint64 step
# Raw tracking error e_i = x_i^d - x_i (2.1).
float64[] e
# Weighted error w_i = c_i e_i, the quantity the synchronization goal (2.7) makes equal on all agents.
float64[] w
# Its time derivative w_i' = c_i' e_i + c_i e_i' (units per second).
float64[] w_dot
# The synchronization error this agent computed, eps_i = w_i - w_{i+1} (2.9); zeros on the last
# agent of an open chain (eps_n := 0).
float64[] eps
# Law-specific signal the predecessor's law reads (empty when the law needs none). For the Ch.3
# laws: z_i, agent i's share of z = (I + alpha T)^-1 K_e e' solved around the ring (units of effort).
# For the master-slave law (leader_follower): the master's q, q', a_r (3 m values) its slaves read.
float64[] z
uint8 status
