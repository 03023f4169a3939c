"""QoS profiles of the graph's topics.

Every data topic is reliable: lockstep mode relies on no sample being lost. Depths are generous so
that a burst (the planner publishing ahead) never overwrites an unread sample.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DATA = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)
# Latched: a late subscriber still receives the newest sample (status, /ring, robot descriptions).
LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
