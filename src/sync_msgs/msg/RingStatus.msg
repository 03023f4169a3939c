# The ring as the planner supervises it (latched: transient-local durability), published on every change.

# stamp = sim time of the last change.
std_msgs/Header header
# Number of agents n; agents are numbered 1..n around the ring.
uint32 n
# true: closed ring (eps_n = c_n e_n - c_1 e_1); false: open chain (eps_n := 0, book Fig 2.9).
bool closed
# The topology's kind (sync_control.core.topology): ring, chain or leader_follower. A bag recorded
# before this field has none: its kind is read from closed.
string topology
# Agents the planner abandoned (1-based; Ch.8 Remark 8.3): from step abandoned_from_step[j] on,
# their neighbours use w = w' = 0 for them (virtual robots, e = 0) and their drives get no effort.
# One entry per abandonment: an agent readmitted and abandoned again has two.
uint32[] abandoned
uint64[] abandoned_from_step
# Why each was abandoned (the policy that fired, or the reason given to /planner/abandon).
string[] reasons
# The step each was readmitted from (taken back into the ring after the silence rule had abandoned
# it), 0 while it is abandoned. A bag recorded before this field has none: none was readmitted.
uint64[] readmitted_at_step
