"""QoS profiles of the graph's topics.

Every data topic is reliable: lockstep mode relies on no sample being lost. Depths are generous so
that a burst (the planner publishing ahead) never overwrites an unread sample.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DATA = QoSProfile(
    depth=1000,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# What a lockstep node subscribes data with: keep all. A reader's history is shared by every writer
# of the topic, so under KEEP_LAST an outside publisher's flood can evict a genuine sample; under
# KEEP_ALL it can only delay it.
DATA_IN = QoSProfile(
    depth=1000,
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def inbound(lockstep: bool) -> QoSProfile:
    """The data subscriptions' QoS: DATA_IN, every sample, in lockstep; DATA in realtime.

    In realtime the newest sample is what counts, and a frozen node must not wake up to a backlog
    of the whole freeze.
    """
    return DATA_IN if lockstep else DATA


# Latched: a late subscriber still receives the newest sample (status, /ring, robot descriptions).
LATCHED = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
