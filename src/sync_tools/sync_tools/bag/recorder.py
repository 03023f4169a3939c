"""The `/recorder` node: records ROS 2 topics into a rosbag2 MCAP bag, as there is no `ros2 bag`.

    recorder -o DIR [TOPIC ...] [--topics-file FILE] [--ready-file PATH] [--run-id ID]
             [--compression zstd|lz4|none] [--max-bag-size BYTES] [--max-bag-duration S]

With no topics it records every topic of the ROS domain: it polls the graph and subscribes to each
new topic that is not hidden as it appears, with a QoS that matches all its publishers, and stores
their offered QoS with the topic. Messages are taken raw, CDR bytes straight into the bag, and
stamped with the wall-clock time of receipt. SIGINT or SIGTERM closes the bag cleanly and exits 0;
after a SIGKILL every completed chunk stays readable (`bag.sh reindex`).

With --run-id, the topics the topics file marks `identity: true`, whose messages carry the run's
identity in their header frame_id, are recorded only from that run. A message whose frame_id is
neither ID nor "ID:...", another graph's on the same domain or a stray publisher's, is left out
and counted, and the count is stored in the bag's custom_data (sync_control.foreign_messages).
"""

import argparse
import signal
import sys
import threading
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rclpy.utilities import remove_ros_args

from sync_control.core.fields import Field

from ..options import add_option
from .metadata import FOREIGN_KEY, update_custom_data
from .qos import discovered, weakest_qos
from .reader import message_class
from .writer import COMPRESSIONS, BagWriter, message_definition, type_hash

DISCOVERY_PERIOD_S = 0.2
# Bounds what a SIGKILL can lose to about this much recording, however slow the topics are.
FLUSH_PERIOD_S = 1.0
SPIN_SLICE_S = 0.1
# Subscription history: how far the Python callback may fall behind before messages are dropped.
# At 1000, a 20000-message burst on a loaded 2-core machine lost 724; at 10000 it lost none.
# Fast DDS allocates the history as it fills, so an idle deep history costs nothing.
DEPTH = 10000
# On shutdown, keep taking messages that already arrived until a slice brings none, at most this.
DRAIN_LIMIT_S = 2.0
# Split limits (0: none): below 64 KiB or 0.1 s a file would be mostly its own schemas, channels and
# summary.
MAX_BAG_SIZE = Field(
    "split into a new .mcap past this size; 0: never", "integer", "bytes", 64 * 1024, 10**12, default=0
)
MAX_BAG_DURATION = Field("split into a new .mcap after this long; 0: never", "number", "s", 0.1, 86400.0, default=0.0)
NO_SPLIT = (0,)
# A type without a Python module, a .msg file or a type hash here: such topics are skipped.
_UNKNOWN_TYPE = (ImportError, AttributeError, KeyError, ValueError, OSError)


# CDR of a message that starts with std_msgs/Header: 4 bytes of encapsulation, the stamp (8), then
# frame_id as a uint32 length (with its NUL) and its bytes.
_FRAME_ID_AT = 12


def frame_id_is(data: bytes, run_id: bytes) -> bool:
    """True when a header-first message's raw frame_id is `run_id` or starts with `run_id:`."""
    end = _FRAME_ID_AT + 4 + len(run_id)
    return data[_FRAME_ID_AT + 4 : end] == run_id and data[end : end + 1] in (b"\0", b":")


def subscription_qos(publishers) -> QoSProfile:
    """A QoS that matches every publisher of a topic, from `get_publishers_info_by_topic`."""
    return weakest_qos(discovered(publishers), DEPTH)


class Recorder(Node):
    """Subscribes raw to the wanted topics and writes what arrives into a BagWriter.

    `topics` None means every topic discovered. `preset` topics, {name: type}, are subscribed at
    once with reliable volatile QoS of depth DEPTH; they enter the bag on their first message, when
    the publishers and the QoS they offer are known. Once a preset topic's publishers turn out to be
    all transient-local and nothing has arrived yet, its subscription is replaced by a
    transient-local one, which DDS hands the latched sample. `match_only` topics are subscribed but
    not written, so their publishers still see the recorder they wait for (`expect_recorder`).
    """

    def __init__(
        self,
        bag: BagWriter,
        topics: set[str] | None,
        preset: dict[str, str],
        match_only: set[str] = frozenset(),
        run_id: str | None = None,
        identity: set[str] = frozenset(),
    ):
        super().__init__("recorder", enable_rosout=False, start_parameter_services=False)
        self.bag = bag
        self._match_only = set(match_only)
        self._run_id = None if run_id is None else run_id.encode()
        self._identity = set(identity)
        self.foreign = 0
        self._wanted = None if topics is None else set(topics) | set(preset)
        self._recorded: dict[str, object] = {}
        self._unrecordable: set[str] = set()
        reliable = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        for name, type_name in preset.items():
            self._subscribe(name, type_name, reliable)
        # Preset topics whose publishers have not been seen yet (see the class docstring).
        self._unsettled = {name: preset[name] for name in self._recorded if name not in self._match_only}
        self.create_timer(DISCOVERY_PERIOD_S, self._discover)
        self.create_timer(FLUSH_PERIOD_S, bag.flush)

    @property
    def subscribed_topics(self) -> list[str]:
        return sorted(self._recorded)

    def _settle_latched(self) -> None:
        for name, type_name in list(self._unsettled.items()):
            publishers = self.get_publishers_info_by_topic(name)
            if not publishers:
                continue
            del self._unsettled[name]
            qos = subscription_qos(publishers)
            if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL and not self.bag.has_topic(name):
                self.destroy_subscription(self._recorded.pop(name))
                self._subscribe(name, type_name, qos, [p.qos_profile for p in publishers])

    def _discover(self) -> None:
        if self._unsettled:
            self._settle_latched()
        if self._wanted is not None and not self._wanted - set(self._recorded):
            return
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or name in self._unrecordable:
                continue
            if self._wanted is None and topic_or_service_is_hidden(name):
                continue
            if self._wanted is not None and name not in self._wanted:
                continue
            publishers = self.get_publishers_info_by_topic(name)
            if publishers:
                self._subscribe(name, types[0], subscription_qos(publishers), [p.qos_profile for p in publishers])

    def _subscribe(self, name: str, type_name: str, qos: QoSProfile, offered=None) -> None:
        """Subscribe raw; with `offered`, the publishers' QoS, also add the topic to the bag."""
        try:
            msg_class = message_class(type_name)
            # Resolved now so that adding the topic later, on its first message, cannot fail.
            message_definition(type_name)
            type_hash(type_name)
            if offered is not None:
                self.bag.add_topic(name, type_name, offered)
        except _UNKNOWN_TYPE as error:
            self.get_logger().warning(f"not recording {name} ({type_name}): {error}")
            self._unrecordable.add(name)
            return
        self._recorded[name] = self.create_subscription(msg_class, name, self._callback(name, type_name), qos, raw=True)

    def _callback(self, topic: str, type_name: str):
        if topic in self._match_only:
            return lambda data: None
        bag = self.bag
        write = bag.write
        run_id = self._run_id if topic in self._identity else None

        # EventsExecutor cannot deliver message info (its two-argument callbacks fail with
        # "SystemError: null argument"), so publish time is the receipt time as well.
        def on_message(data: bytes) -> None:
            if run_id is not None and not frame_id_is(data, run_id):
                self.foreign += 1
                self.get_logger().warning(
                    f"left out {self.foreign} message(s) of another run or publisher (last on {topic})",
                    throttle_duration_sec=1.0,
                )
                return
            now = time.time_ns()
            if not bag.has_topic(topic):
                bag.add_topic(topic, type_name, [p.qos_profile for p in self.get_publishers_info_by_topic(topic)])
            write(topic, data, now, now)

        return on_message


def _read_topics_file(path: Path) -> list[dict]:
    return yaml.safe_load(Path(path).read_text()) or []


def _write_ready_file(path: Path, topics: list[str]) -> None:
    # Written whole and renamed into place, so a poller never reads a partial file.
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(f"{topic}\n" for topic in topics))
    tmp.replace(path)


def _parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="recorder", description=__doc__.splitlines()[0])
    parser.add_argument(
        "-o", "--output", required=True, type=Path, help="bag directory to create (must not exist or be empty)"
    )
    parser.add_argument("topics", nargs="*", help="topics to record (default: all discovered)")
    parser.add_argument(
        "--topics-file", type=Path, help="YAML list of {name, type} to subscribe to before publishers exist"
    )
    parser.add_argument("--ready-file", type=Path, help="file to write once the --topics-file subscriptions exist")
    parser.add_argument(
        "--match-only",
        nargs="+",
        default=[],
        metavar="TOPIC",
        help="subscribe to these topics but write none of their messages",
    )
    parser.add_argument(
        "--run-id",
        metavar="ID",
        help="record the topics-file topics marked identity: true only from the run ID (header frame_id ID or ID:...)",
    )
    parser.add_argument(
        "--compression",
        choices=sorted(COMPRESSIONS),
        default="zstd",
        help="MCAP chunk compression (default zstd, as rosbag2_storage_mcap)",
    )
    add_option(parser, MAX_BAG_SIZE, "--max-bag-size", also=NO_SPLIT, metavar="BYTES")
    add_option(parser, MAX_BAG_DURATION, "--max-bag-duration", also=NO_SPLIT, metavar="S")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    args = _parse_args(remove_ros_args(argv)[1:])
    entries = _read_topics_file(args.topics_file) if args.topics_file else []
    preset = {entry["name"]: entry["type"] for entry in entries}
    identity = {entry["name"] for entry in entries if entry.get("identity")}
    wanted = set(args.topics) if args.topics or preset else None

    try:
        bag = BagWriter(
            args.output,
            compression=args.compression,
            max_bag_size_bytes=args.max_bag_size,
            max_bag_duration_ns=int(args.max_bag_duration * 1e9),
        )
    except ValueError as error:
        print(f"recorder: {error}", file=sys.stderr)
        return 2
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = Recorder(bag, wanted, preset, set(args.match_only), args.run_id, identity)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        if args.ready_file:
            _write_ready_file(args.ready_file, node.subscribed_topics)
        while not stop.is_set():
            executor.spin_once(timeout_sec=SPIN_SLICE_S)
        deadline = time.monotonic() + DRAIN_LIMIT_S
        count = -1
        while bag.message_count != count and time.monotonic() < deadline:
            count = bag.message_count
            executor.spin_once(timeout_sec=0.05)
    finally:
        # The bag first: the node teardown below can hang, and the data must not depend on it.
        bag.close()
        if args.run_id is not None:
            update_custom_data(args.output, {FOREIGN_KEY: node.foreign})
        node.get_logger().info(f"recorder: {bag.message_count} messages on {bag.topic_count} topics -> {args.output}")
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
