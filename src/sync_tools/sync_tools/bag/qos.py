"""The one QoS rule for meeting every publisher of a topic, as recorded or as discovered.

Reliable only if every publisher is, transient-local only if there is one and every one is, as
`ros2 bag record` and `ros2 topic echo` choose. DDS matches no best-effort writer to a reliable
reader and no volatile writer to a transient-local reader, so a reader asking for more loses the
weaker publishers' messages, and a replayed publisher offering more keeps readers from matching.
"""

from __future__ import annotations

from collections.abc import Iterable

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def weakest_qos(offered: Iterable[tuple[bool, bool]], depth: int) -> QoSProfile:
    """A KEEP_LAST(depth) QoS compatible with every (reliable, transient_local) profile offered."""
    offered = list(offered)
    reliable = all(r for r, _ in offered)
    latched = bool(offered) and all(t for _, t in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def discovered(endpoints) -> list[tuple[bool, bool]]:
    """The (reliable, transient_local) profiles of `get_publishers_info_by_topic` results."""
    return [
        (
            e.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
            e.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
        )
        for e in endpoints
    ]


def recorded(profiles: Iterable[dict]) -> list[tuple[bool, bool]]:
    """The (reliable, transient_local) profiles of a bag's offered_qos_profiles (metadata v9)."""
    return [(p.get("reliability") == "reliable", p.get("durability") == "transient_local") for p in profiles]
