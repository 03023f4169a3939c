"""BagWriter output read back by three independent readers, and by our own reader."""

import shutil
import time
import warnings
from pathlib import Path

import pytest
import yaml
from ament_index_python import get_package_share_directory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState
from sync_msgs.msg import SyncError

from sync_tools.bag.reader import bag_info, decode, read_messages
from sync_tools.bag.writer import BagWriter, message_definition, type_hash

pytestmark = pytest.mark.inprocess  # no ROS graph (conftest)

with warnings.catch_warnings():
    # The module warns that it is deprecated in favour of make_reader; the brief asks for it.
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

SYNC = "/agent_1/sync_error"
JOINTS = "/joint_states"
SYNC_TYPE = "sync_msgs/msg/SyncError"
JOINT_TYPE = "sensor_msgs/msg/JointState"
TYPES = {SYNC: SYNC_TYPE, JOINTS: JOINT_TYPE}
N_SYNC = 600
T0 = 1_700_000_000_000_000_000
JOINT_QOS = {
    "history": "keep_last",
    "depth": 5,
    "reliability": "best_effort",
    "durability": "volatile",
    "deadline": {"sec": 0, "nsec": 0},
    "lifespan": {"sec": 0, "nsec": 0},
    "liveliness": "automatic",
    "liveliness_lease_duration": {"sec": 0, "nsec": 0},
    "avoid_ros_namespace_conventions": False,
}


# Every float64[] is non-empty: for each empty one, rclpy's serialize_message (rmw_fastrtps)
# returns 4 stray bytes after the CDR payload, and rosbags rejects more than 3. Raw subscriptions
# get exact payloads off the wire, so recorded bags are not affected.
def _sync_error(i):
    msg = SyncError(agent=3, step=i, e=[0.1 * i, -0.2 * i], w=[1.5 * i], w_dot=[0.0], eps=[-1.0], z=[2.0], status=i % 3)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 10_000_000, 1_000_000_000)
    msg.header.frame_id = f"f{i}"
    return msg


def _joint_state(i):
    return JointState(name=["shoulder", "elbow"], position=[0.01 * i, -0.01 * i], velocity=[float(i)], effort=[0.5])


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    """A bag of 600 SyncError and 300 JointState messages over many small chunks.

    Each JointState is logged 1.5 ms before the SyncError written just ahead of it, so file
    order differs from log-time order. Returns (bag dir, expected [(topic, log_time, step)]).
    """
    directory = tmp_path_factory.mktemp("sample") / "run"
    expected = []
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with BagWriter(directory, chunk_size_bytes=8 * 1024) as bag:
        bag.add_topic(SYNC, SYNC_TYPE, [latched])
        bag.add_topic(JOINTS, JOINT_TYPE, [JOINT_QOS])
        for i in range(N_SYNC):
            t = T0 + i * 1_000_000 + 2_000_000
            bag.write(SYNC, serialize_message(_sync_error(i)), t, t - 100)
            expected.append((SYNC, t, i))
            if i % 2:
                bag.write(JOINTS, serialize_message(_joint_state(i)), t - 1_500_000, t)
                expected.append((JOINTS, t - 1_500_000, i))
    expected.sort(key=lambda item: item[1])
    return directory, expected


def _check_message(topic, msg, step):
    if topic == SYNC:
        assert (msg.agent, msg.step, list(msg.e), list(msg.w)) == (3, step, [0.1 * step, -0.2 * step], [1.5 * step])
        assert msg.header.frame_id == f"f{step}"
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(step * 10_000_000, 1_000_000_000)
    else:
        assert list(msg.name) == ["shoulder", "elbow"]
        assert list(msg.position) == [0.01 * step, -0.01 * step]


def test_rosbags_reader_sees_counts_order_qos_hash_and_raw_bytes(sample):
    directory, expected = sample
    with Reader(directory) as reader:
        assert reader.message_count == len(expected)
        connections = {c.topic: c for c in reader.connections}
        assert connections[SYNC].msgtype == SYNC_TYPE
        assert connections[SYNC].msgcount == N_SYNC
        assert connections[JOINTS].msgcount == N_SYNC // 2
        assert connections[SYNC].digest == type_hash(SYNC_TYPE)
        qos = connections[SYNC].ext.offered_qos_profiles[0]
        assert (qos.reliability.name, qos.durability.name, qos.depth) == ("RELIABLE", "TRANSIENT_LOCAL", 10)
        assert connections[JOINTS].ext.offered_qos_profiles[0].reliability.name == "BEST_EFFORT"
        got = [(c.topic, t, raw) for c, t, raw in reader.messages()]
    assert [(topic, t) for topic, t, _ in got] == [(topic, t) for topic, t, _ in expected]
    for (topic, _, raw), (_, _, step) in zip(got, expected):
        _check_message(topic, decode(TYPES[topic], raw), step)


def test_anyreader_builds_every_type_from_the_bags_own_definitions(sample):
    directory, expected = sample
    with AnyReader([directory], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
    assert [(topic, t) for topic, t, _ in got] == [(topic, t) for topic, t, _ in expected]
    for (topic, _, msg), (_, _, step) in zip(got, expected):
        _check_message(topic, msg, step)


def test_mcap_ros2_decodes_every_message_in_log_time_order(sample):
    directory, expected = sample
    got = list(read_ros2_messages(str(directory / "run_0.mcap")))
    assert [(m.channel.topic, m.log_time_ns) for m in got] == [(t, lt) for t, lt, _ in expected]
    for m, (_, _, step) in zip(got, expected):
        _check_message(m.channel.topic, m.ros_msg, step)


def test_metadata_yaml_is_version_9_without_anchors(sample):
    directory, expected = sample
    text = (directory / "metadata.yaml").read_text()
    assert "&id" not in text and "*id" not in text
    info = yaml.safe_load(text)["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["message_count"] == len(expected)
    assert info["relative_file_paths"] == ["run_0.mcap"]
    assert info["starting_time"]["nanoseconds_since_epoch"] == expected[0][1]
    assert info["duration"]["nanoseconds"] == expected[-1][1] - expected[0][1]
    assert info["files"][0]["message_count"] == len(expected)
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics[SYNC]["message_count"] == N_SYNC
    sync_meta = topics[SYNC]["topic_metadata"]
    assert sync_meta["type"] == SYNC_TYPE
    assert sync_meta["serialization_format"] == "cdr"
    assert sync_meta["type_description_hash"].startswith("RIHS01_")
    assert sync_meta["offered_qos_profiles"][0]["durability"] == "transient_local"
    assert topics[JOINTS]["topic_metadata"]["offered_qos_profiles"] == [JOINT_QOS]


def test_schema_text_is_msg_text_then_dependencies_depth_first():
    def msg_text(package, name):
        return Path(get_package_share_directory(package), "msg", f"{name}.msg").read_text()

    rule = "=" * 80
    assert message_definition(SYNC_TYPE) == (
        msg_text("sync_msgs", "SyncError")
        + f"\n{rule}\nMSG: std_msgs/Header\n"
        + msg_text("std_msgs", "Header")
        + f"\n{rule}\nMSG: builtin_interfaces/Time\n"
        + msg_text("builtin_interfaces", "Time")
    )


def test_own_reader_filters_decodes_and_summarises(sample):
    directory, expected = sample
    got = list(read_messages(directory, topics=[SYNC]))
    assert [t for _, _, t, _ in got] == [t for topic, t, _ in expected if topic == SYNC]
    assert {type_name for _, type_name, _, _ in got} == {SYNC_TYPE}
    assert [decode(SYNC_TYPE, raw).step for _, _, _, raw in got] == list(range(N_SYNC))
    info = bag_info(directory)
    assert info["complete"] is True
    assert info["message_count"] == len(expected)
    assert info["start_ns"] == expected[0][1] and info["end_ns"] == expected[-1][1]
    assert info["topics"] == {
        SYNC: {"type": SYNC_TYPE, "message_count": N_SYNC},
        JOINTS: {"type": JOINT_TYPE, "message_count": N_SYNC // 2},
    }
    assert info["size_bytes"] == (directory / "run_0.mcap").stat().st_size


def test_refuses_a_non_empty_directory(tmp_path):
    (tmp_path / "old.txt").write_text("x")
    with pytest.raises(ValueError, match="not empty"):
        BagWriter(tmp_path)


def test_every_truncation_reads_a_growing_prefix(sample, tmp_path):
    """A file cut anywhere (a killed writer) reads as a prefix of the messages, never an error."""
    directory, expected = sample
    data = (directory / "run_0.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    previous = 0
    for size in range(0, len(data), len(data) // 150):
        cut.write_bytes(data[:size])
        got = [(topic, t) for topic, _, t, _ in read_messages(cut)]
        assert len(got) >= previous
        assert set(got) <= {(topic, t) for topic, t, _ in expected}
        assert got == sorted(got, key=lambda item: item[1])
        previous = len(got)
    shutil.copy(directory / "run_0.mcap", cut)
    assert len(list(read_messages(cut))) == len(expected)


def test_writes_thousands_of_messages_per_second(tmp_path):
    data = bytes(100)
    count = 50_000
    start = time.perf_counter()
    with BagWriter(tmp_path / "fast") as bag:
        bag.add_topic("/x", SYNC_TYPE)
        for i in range(count):
            bag.write("/x", data, i, i)
    rate = count / (time.perf_counter() - start)
    assert rate > 5_000, f"{rate:.0f} messages/s"


def test_a_bag_recorded_with_an_older_message_definition_is_decoded_by_its_stored_one(tmp_path):
    """A RingStatus of a release before abandonment (no abandoned_from_step, no reasons): the current
    class cannot deserialize it, so read_decoded uses the definition the bag stores."""
    from mcap_ros2.writer import Writer

    from sync_tools.bag.reader import read_decoded

    path = tmp_path / "old.mcap"
    with open(path, "wb") as stream:
        writer = Writer(stream)
        old = writer.register_msgdef(
            "sync_msgs/msg/RingStatus",
            "std_msgs/Header header\nuint32 n\nbool closed\n"
            "uint32[] abandoned\n" + "=" * 80 + "\nMSG: std_msgs/Header\n"
            "builtin_interfaces/Time stamp\nstring frame_id\n"
            + "=" * 80
            + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
        )
        writer.write_message(
            "/ring",
            old,
            {"header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": ""}, "n": 3, "closed": True, "abandoned": [2]},
            log_time=5,
        )
        writer.finish()
    ((topic, type_name, log_time, msg),) = read_decoded(path)
    assert (topic, type_name, log_time) == ("/ring", "sync_msgs/msg/RingStatus", 5)
    assert (msg.n, msg.closed, list(msg.abandoned), msg.header.stamp.nanosec) == (3, True, [2], 2)
    assert not hasattr(msg, "reasons")
