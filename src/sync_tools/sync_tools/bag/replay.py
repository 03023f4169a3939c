"""Replay a rosbag2 MCAP bag: republish its raw messages with the recorded timing and QoS.

    replay BAG [--rate R] [--topics TOPIC ...] [--clock [HZ]] [--loop] [--start-offset S]
               [--wait-for-subscribers N] [--wait-timeout S]

Message m is due at t0 + (log_time(m) - origin) / R on the steady clock, t0 being the start of
the replay and origin the bag's first log time plus the start offset. Each deadline comes from
the recorded time itself, so errors never accumulate. The error actual - intended of every
publish is measured, and its p50, p99 and max are printed with the message count at the end.

Each topic is published with the QoS its recorded publishers offered: reliable only if all were,
transient-local only if all were, keep-last with the largest recorded depth. A recorded depth of
0, unknown, gives depth 1 to a transient-local topic, so a late subscriber sees the newest sample,
and depth 1000 to a volatile one, so no burst overwrites a sample.

/clock: without --clock, a recorded /clock is replayed like any other selected topic. With
--clock, a bag that has /clock replays exactly its recorded /clock messages, the sim's time, even
when --topics leaves it out; a bag without one gets a synthetic /clock at HZ, default 40, carrying
the bag's log time of that instant. Never both, so use_sim_time nodes see one time.

SIGINT or SIGTERM stops the replay (exit 0). A missing bag or a bad option: one error line, exit 2.
No subscriber within --wait-timeout: exit 1 naming the topics.
"""

import argparse
import signal
import sys
import threading
import time
from array import array
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from sync_control.core.fields import Field

from ..options import add_option
from .qos import recorded, weakest_qos
from .reader import message_class, read_messages, scan_metadata

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
# Depth for a volatile topic recorded without offered QoS or depth, and for the synthetic /clock.
DEFAULT_DEPTH = 1000
# Depth for a transient-local topic recorded without depth: the newest sample, what latching means.
LATCHED_DEPTH = 1
# The options that take a number.
RATE = Field("the time scale: 2 replays twice as fast", "number", "", 0.01, 100.0, default=1.0)
CLOCK_HZ = Field(
    "publish /clock: the recorded one if the bag has it, else a synthetic one at HZ",
    "number",
    "Hz",
    1.0,
    10000.0,
    default=40.0,
)
START_OFFSET = Field("skip the bag's first S seconds", "number", "s", 0.0, 1e9, default=0.0)
WAIT_FOR_SUBSCRIBERS = Field("start once every topic has N subscribers", "integer", "", 0, 1000, default=0)
WAIT_TIMEOUT = Field("how long to wait for them", "number", "s", 0.1, 3600.0, default=30.0)
ACK_TIMEOUT_S = 5.0
POLL_S = 0.01


def due_ns(log_ns, origin_ns: int, rate: float):
    """Steady-clock offset from the replay's start at which a message logged at log_ns is due.

    (log_ns - origin_ns) / rate, for a scalar or a numpy array of log times.
    """
    return np.round((np.asarray(log_ns, dtype=np.int64) - origin_ns) / rate).astype(np.int64)


def timing_summary(errors_ns: Sequence[int]) -> dict[str, float]:
    """p50, p99 and max of publish-time errors (actual - intended), in nanoseconds."""
    errors = np.asarray(errors_ns, dtype=np.int64)
    if errors.size == 0:
        return {"count": 0, "p50_ns": 0.0, "p99_ns": 0.0, "max_ns": 0.0}
    p50, p99 = np.percentile(errors, [50, 99])
    return {"count": int(errors.size), "p50_ns": float(p50), "p99_ns": float(p99), "max_ns": float(errors.max())}


def replay_qos(offered: list[dict]) -> QoSProfile:
    """A publisher QoS from a topic's recorded offered profiles, v9 dicts, with the largest recorded depth.

    It is `qos.weakest_qos`, so every subscription the originals matched also matches the replay.
    """
    qos = weakest_qos(recorded(offered), DEFAULT_DEPTH)
    latched = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    qos.depth = max((int(p.get("depth") or 0) for p in offered), default=0) or (
        LATCHED_DEPTH if latched else DEFAULT_DEPTH
    )
    return qos


def clock_source(bag_topics: Iterable[str], want_clock: bool) -> str | None:
    """Where /clock comes from: "bag" for the recorded /clock, "synthetic" for log time, or None."""
    if not want_clock:
        return None
    return "bag" if CLOCK_TOPIC in set(bag_topics) else "synthetic"


def _parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="replay", description=__doc__.splitlines()[0])
    parser.add_argument("bag", type=Path, help="bag directory (or one .mcap file)")
    add_option(parser, RATE, "--rate", metavar="R")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="replay only these topics")
    add_option(parser, CLOCK_HZ, "--clock", nargs="?", const=CLOCK_HZ.default, default=None, metavar="HZ")
    parser.add_argument("--loop", action="store_true", help="start over at the end, until stopped")
    add_option(parser, START_OFFSET, "--start-offset", metavar="S")
    add_option(parser, WAIT_FOR_SUBSCRIBERS, "--wait-for-subscribers", metavar="N")
    add_option(parser, WAIT_TIMEOUT, "--wait-timeout", metavar="S")
    args = parser.parse_args(argv)
    return args


class Player:
    """Publishers for a bag's topics and the timed publishing loop; it needs no executor."""

    def __init__(self, node, topics: dict[str, dict], clock: str | None, clock_hz: float):
        self.node = node
        self.publishers = {}
        for name, topic in topics.items():
            try:
                msg_class = message_class(topic["type"])
            except (ImportError, AttributeError, ValueError) as error:
                print(f"replay: skipping {name}: type {topic['type']} unknown here ({error})", file=sys.stderr)
                continue
            self.publishers[name] = node.create_publisher(msg_class, name, replay_qos(topic["offered_qos_profiles"]))
        self.clock_period_ns = 0
        if clock == "synthetic":
            self.clock_period_ns = int(round(1e9 / clock_hz))
            self.clock_publisher = node.create_publisher(
                message_class(CLOCK_TYPE),
                CLOCK_TOPIC,
                QoSProfile(
                    history=HistoryPolicy.KEEP_LAST, depth=DEFAULT_DEPTH, reliability=ReliabilityPolicy.RELIABLE
                ),
            )
        self.errors_ns = array("q")
        self.count = 0

    def all_publishers(self) -> dict[str, object]:
        """The bag's topics' publishers and, with a synthetic clock, /clock's: {topic: publisher}."""
        extra = {CLOCK_TOPIC: self.clock_publisher} if self.clock_period_ns else {}
        return {**self.publishers, **extra}

    def wait_for_subscribers(self, count: int, timeout_s: float, stop: threading.Event) -> list[str]:
        """Poll until every publisher has `count` subscribers; the topics still short of them."""
        deadline = time.monotonic() + timeout_s
        while True:
            short = sorted(name for name, pub in self.all_publishers().items() if pub.get_subscription_count() < count)
            if not short or stop.is_set() or time.monotonic() > deadline:
                return short
            time.sleep(POLL_S)

    def play(self, messages, origin_ns: int, end_ns: int, rate: float, t0_ns: int, stop: threading.Event) -> None:
        """Publish one pass of `messages`, in log-time order, from the steady-clock start t0_ns."""
        clock_msg = self.clock_publisher.msg_type() if self.clock_period_ns else None
        next_tick = t0_ns
        end_due = t0_ns + int(due_ns(end_ns, origin_ns, rate))
        for topic, _type, log_ns, raw in messages:
            if stop.is_set():
                return
            publisher = self.publishers.get(topic)
            if publisher is None or log_ns < origin_ns:
                continue
            target = t0_ns + int(due_ns(log_ns, origin_ns, rate))
            while clock_msg is not None and next_tick <= min(target, end_due):
                self._publish_clock(clock_msg, next_tick, t0_ns, origin_ns, rate, stop)
                next_tick += self.clock_period_ns
            if not _wait_until(target, stop):
                return
            now = time.monotonic_ns()
            publisher.publish(raw)
            self.errors_ns.append(now - target)
            self.count += 1
        while clock_msg is not None and next_tick <= end_due and not stop.is_set():
            self._publish_clock(clock_msg, next_tick, t0_ns, origin_ns, rate, stop)
            next_tick += self.clock_period_ns

    def _publish_clock(self, msg, tick_ns: int, t0_ns: int, origin_ns: int, rate: float, stop: threading.Event) -> None:
        if not _wait_until(tick_ns, stop):
            return
        bag_ns = origin_ns + int(round((tick_ns - t0_ns) * rate))
        msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        self.clock_publisher.publish(msg)

    def wait_for_acks(self) -> None:
        """Wait, up to ACK_TIMEOUT_S each, until reliable subscribers have acknowledged every message."""
        for publisher in self.all_publishers().values():
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))


def _wait_until(target_ns: int, stop: threading.Event) -> bool:
    """Sleep until the steady clock reaches target_ns; False if stopped meanwhile."""
    delay = target_ns - time.monotonic_ns()
    if delay > 0:
        return not stop.wait(delay * 1e-9)
    return not stop.is_set()


def _fail(message: str) -> int:
    print(f"replay: error: {message}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    args = _parse_args(remove_ros_args(argv)[1:])
    try:
        metadata, _complete = scan_metadata(args.bag)
    except FileNotFoundError as error:
        return _fail(str(error))
    topics = {
        entry["topic_metadata"]["name"]: {
            "type": entry["topic_metadata"]["type"],
            "offered_qos_profiles": entry["topic_metadata"]["offered_qos_profiles"],
        }
        for entry in metadata["topics_with_message_count"]
    }
    if args.topics:
        unknown = sorted(set(args.topics) - set(topics))
        if unknown:
            return _fail(f"--topics {' '.join(unknown)}: not in {args.bag}; it has {', '.join(sorted(topics))}")
    clock = clock_source(topics, args.clock is not None)
    selected = set(args.topics or topics) | ({CLOCK_TOPIC} if clock == "bag" else set())
    start_ns = metadata["starting_time"]["nanoseconds_since_epoch"]
    end_ns = start_ns + metadata["duration"]["nanoseconds"]
    origin_ns = start_ns + int(round(args.start_offset * 1e9))
    if args.start_offset and origin_ns > end_ns:
        return _fail(f"--start-offset {args.start_offset} s: the bag lasts only {(end_ns - start_ns) * 1e-9:.3f} s")

    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("replay", enable_rosout=False, start_parameter_services=False)
    try:
        player = Player(node, {n: topics[n] for n in sorted(selected)}, clock, args.clock or CLOCK_HZ.default)
        if args.wait_for_subscribers:
            short = player.wait_for_subscribers(args.wait_for_subscribers, args.wait_timeout, stop)
            if short and not stop.is_set():
                print(
                    f"replay: error: fewer than {args.wait_for_subscribers} subscribers after "
                    f"{args.wait_timeout} s on {', '.join(short)}",
                    file=sys.stderr,
                )
                return 1
        began = t0 = time.monotonic_ns()
        while not stop.is_set():
            player.play(read_messages(args.bag, sorted(player.publishers)), origin_ns, end_ns, args.rate, t0, stop)
            if not args.loop:
                break
            t0 += int(due_ns(end_ns, origin_ns, args.rate))
            _wait_until(t0, stop)
        elapsed = (time.monotonic_ns() - began) * 1e-9
        player.wait_for_acks()
        timing = timing_summary(player.errors_ns)
        print(
            f"replay: {player.count} messages on {len(player.publishers)} topics in "
            f"{elapsed:.3f} s (rate {args.rate:g}, clock {clock or 'off'})"
            f"{', interrupted' if stop.is_set() else ''}; timing error "
            f"p50 {timing['p50_ns'] * 1e-3:.0f} us, p99 {timing['p99_ns'] * 1e-3:.0f} us, "
            f"max {timing['max_ns'] * 1e-3:.0f} us",
            flush=True,
        )
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
