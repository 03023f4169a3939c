# Life-cycle state of one node of the graph (latched: transient-local), on /<namespace>/status.
# The sim starts stepping only when every agent and the planner report READY; every node exits
# when the sim reports DONE or FAILED.

uint8 STARTING = 0
# All of this node's publishers have matched the subscribers the run needs.
uint8 READY = 1
uint8 RUNNING = 2
# Running, but a neighbour's data is stale (realtime mode), an agent was abandoned, ring-uniform
# gains differ, or the run is outside its guarantees (unproven, or delays beyond the checked ones).
uint8 DEGRADED = 3
uint8 DONE = 4
uint8 FAILED = 5

# stamp = sim time of the change.
std_msgs/Header header
# Fully qualified node name, e.g. /agent_2/controller.
string node
uint8 state
# Human-readable reason for DEGRADED/FAILED ("diverged at step k: ..."), empty otherwise.
string detail
