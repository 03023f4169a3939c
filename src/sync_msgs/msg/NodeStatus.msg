# Life-cycle state of one node of the graph (latched: transient-local), on /<namespace>/status.
# The sim starts stepping only when every agent and the planner report READY; every node exits
# when the sim reports DONE or FAILED.

uint8 STARTING = 0
# All of this node's publishers have matched the subscribers the run needs.
uint8 READY = 1
uint8 RUNNING = 2
# Running, but a neighbour's data is stale (realtime mode) or an agent was abandoned.
uint8 DEGRADED = 3
uint8 DONE = 4
uint8 FAILED = 5

# stamp = sim time of the change.
std_msgs/Header header
# Fully qualified node name, e.g. /agent_2/controller.
string node
uint8 state
# Human-readable reason for DEGRADED/FAILED, empty otherwise.
string detail
