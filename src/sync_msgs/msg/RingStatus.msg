# The ring as the planner supervises it (latched: transient-local durability).

# stamp = sim time of the last change.
std_msgs/Header header
# Number of agents n; agents are numbered 1..n around the ring.
uint32 n
# true: closed ring (eps_n = c_n e_n - c_1 e_1); false: open chain (eps_n := 0, book Fig 2.9).
bool closed
# Agents the planner abandoned (1-based); their neighbours use w = 0 for them (Ch.8 Remark 8.3).
uint32[] abandoned
