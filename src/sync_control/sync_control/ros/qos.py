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
# of the topic, so with KEEP_LAST an outside publisher's flood (1,000 forged commands a second)
# evicted a genuine sample whenever the node fell a second behind, and the lockstep run stalled;
# with KEEP_ALL a flood can only delay it (the reliable protocol resends what did not fit).
DATA_IN = QoSProfile(
    depth=1000,
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def inbound(lockstep: bool) -> QoSProfile:
    """The data subscriptions' QoS: every sample in lockstep (DATA_IN); in realtime the newest is
    what counts, and a frozen node must not wake up to a backlog of the whole freeze (DATA).
    """
    return DATA_IN if lockstep else DATA


# Latched: a late subscriber still receives the newest sample (status, /ring, robot descriptions).
LATCHED = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
