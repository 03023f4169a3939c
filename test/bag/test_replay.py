"""Replay: the timing core, and the replay process heard by a real subscriber over DDS."""

import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sync_msgs.msg import SyncError

from sync_tools.bag.reader import read_messages
from sync_tools.bag.replay import clock_source, due_ns, replay_qos, timing_summary
from sync_tools.bag.writer import BagWriter

SUFFIX = f"_{os.getpid()}"
X, Y = "/replay_x" + SUFFIX, "/replay_y" + SUFFIX
SYNC_TYPE = "sync_msgs/msg/SyncError"
T0 = 1_700_000_000_000_000_000
PERIOD_NS = 5_000_000
TIMEOUT_S = 60.0


def _sync(step):
    """A serialized SyncError padded with zeros to a multiple of 4 bytes, as DDS carries it (a
    received payload always is; serialize_message's need not be)."""
    raw = serialize_message(SyncError(agent=2, step=step, e=[float(step)], w=[1.0], w_dot=[0.0], eps=[0.0], z=[0.0]))
    return raw + bytes(-len(raw) % 4)


def _recorded(directory, topic):
    """The payloads of a topic as the bag holds them: rmw leaves CDR padding bytes uninitialized,
    so serializing the same message again need not give the same bytes."""
    return [raw for _, _, _, raw in read_messages(directory, [topic])]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """200 SyncErrors on X every 5 ms (1 s) and 20 on Y every 50 ms; no /clock."""
    directory = tmp_path_factory.mktemp("replay") / "steps"
    with BagWriter(directory) as writer:
        writer.add_topic(X, SYNC_TYPE, [QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)])
        writer.add_topic(Y, SYNC_TYPE, [QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)])
        for step in range(200):
            writer.write(X, _sync(step), T0 + step * PERIOD_NS, T0 + step * PERIOD_NS)
            if step % 10 == 0:
                writer.write(Y, _sync(step), T0 + step * PERIOD_NS + 1, T0 + step * PERIOD_NS + 1)
    return directory


@pytest.fixture(scope="module")
def clock_bag(tmp_path_factory):
    """A sim-time bag: /clock k * 10 ms (k = 0..49) logged 10 ms apart, and X at each tick."""
    directory = tmp_path_factory.mktemp("replay") / "simtime"
    with BagWriter(directory) as writer:
        writer.add_topic(
            "/clock", "rosgraph_msgs/msg/Clock", [QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)]
        )
        writer.add_topic(X, SYNC_TYPE, [QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)])
        for k in range(50):
            t = T0 + k * 10_000_000
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = divmod(k * 10_000_000, 1_000_000_000)
            writer.write("/clock", serialize_message(clock), t, t)
            writer.write(X, _sync(k), t + 1000, t + 1000)
    return directory


class Probe:
    """A subscriber node in this process, spun in a thread: (topic, arrival s, raw bytes)."""

    def __init__(self, domain: int, topics, use_sim_time=False):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(
            "replay_probe" + SUFFIX,
            context=self.context,
            parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)],
        )
        self.received = []
        qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, msg_type in topics.items():
            self.node.create_subscription(msg_type, topic, self._on(topic), qos, raw=True)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _on(self, topic):
        return lambda raw: self.received.append((topic, time.monotonic(), raw))

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for(self, count, timeout=TIMEOUT_S):
        deadline = time.monotonic() + timeout
        while len(self.received) < count and time.monotonic() < deadline:
            time.sleep(0.02)
        return len(self.received)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def probe(ros_env):
    probes = []

    def make(topics, use_sim_time=False):
        probes.append(Probe(int(ros_env["ROS_DOMAIN_ID"]), topics, use_sim_time))
        return probes[-1]

    yield make
    for p in probes:
        p.close()


def _replay(args, env, children, **popen):
    process = subprocess.Popen(
        [sys.executable, "-m", "sync_tools.bag.replay", *map(str, args)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **popen,
    )
    children.append(process)
    return process


def _finish(process):
    out, err = process.communicate(timeout=TIMEOUT_S)
    assert process.returncode == 0, err
    return out


# --- the pure core ---------------------------------------------------------------------------


def test_deadlines_come_from_the_recorded_time_so_they_never_drift():
    log = T0 + np.arange(0, 3_600_000_000_000, 1_000_003, dtype=np.int64)  # an hour, odd period
    due = due_ns(log, T0, 2.0)
    assert due[0] == 0
    # Each deadline is within 0.5 ns of the exact (log - origin) / rate, however far into the bag.
    assert np.abs(due - (log - T0) / 2.0).max() <= 0.5
    assert due_ns(T0 + 3_000_000_000, T0 + 1_000_000_000, 0.5) == 4_000_000_000


def test_timing_summary_percentiles():
    errors = np.arange(1, 1001) * 1000
    summary = timing_summary(errors)
    assert summary["count"] == 1000
    assert summary["p50_ns"] == pytest.approx(500_500)
    assert summary["p99_ns"] == pytest.approx(990_010)
    assert summary["max_ns"] == 1_000_000
    assert timing_summary([])["count"] == 0


def test_replay_qos_keeps_only_what_every_recorded_publisher_offered():
    reliable = {"history": "keep_last", "depth": 1000, "reliability": "reliable", "durability": "volatile"}
    latched = {"history": "keep_last", "depth": 1, "reliability": "reliable", "durability": "transient_local"}
    best_effort = {"history": "keep_last", "depth": 5, "reliability": "best_effort", "durability": "volatile"}
    qos = replay_qos([latched])
    assert (qos.reliability, qos.durability, qos.depth) == (
        ReliabilityPolicy.RELIABLE,
        DurabilityPolicy.TRANSIENT_LOCAL,
        1,
    )
    qos = replay_qos([reliable, best_effort])
    assert (qos.reliability, qos.durability, qos.depth) == (
        ReliabilityPolicy.BEST_EFFORT,
        DurabilityPolicy.VOLATILE,
        1000,
    )
    qos = replay_qos([latched, reliable])
    assert qos.durability == DurabilityPolicy.VOLATILE
    assert replay_qos([]).reliability == ReliabilityPolicy.RELIABLE
    # As discovery reports them (no history, depth 0): latched keeps the newest, data a deep queue.
    unknown = {"history": "unknown", "depth": 0, "reliability": "reliable"}
    assert replay_qos([{**unknown, "durability": "transient_local"}]).depth == 1
    assert replay_qos([{**unknown, "durability": "volatile"}]).depth == 1000


def test_clock_source_is_one_of_bag_or_synthetic_never_both():
    assert clock_source(["/clock", "/x"], True) == "bag"
    assert clock_source(["/x"], True) == "synthetic"
    assert clock_source(["/clock"], False) is None


# --- the replay process ------------------------------------------------------------------------


def test_rate_two_replays_every_message_in_order_at_half_the_intervals(bag, ros_env, children, probe):
    listener = probe({X: SyncError, Y: SyncError})
    process = _replay([bag, "--rate", 2, "--wait-for-subscribers", 1], ros_env, children)
    assert listener.wait_for(220) == 220
    out = _finish(process)
    got = listener.received
    assert [raw for topic, _, raw in got if topic == X] == _recorded(bag, X)
    assert [raw for topic, _, raw in got if topic == Y] == _recorded(bag, Y)
    arrivals = np.array([t for topic, t, _ in got if topic == X])
    # Recorded 5 ms apart, replayed at rate 2: 2.5 ms apart, 0.4975 s from first to last. The
    # listener is a process on a busy host: it takes messages in bursts, so the intervals are
    # judged by the slope of arrival against recorded time, which bursts do not move.
    slope = np.polyfit(np.arange(arrivals.size) * 0.005, arrivals, 1)[0]
    assert slope == pytest.approx(0.5, abs=0.05)
    assert arrivals[-1] - arrivals[0] == pytest.approx(0.4975, abs=0.15)
    found = re.search(r"replay: 220 messages on 2 topics .* p50 (\d+) us, p99 (\d+) us", out)
    assert found, out
    assert int(found.group(1)) <= int(found.group(2))


def test_topics_and_start_offset_select_what_is_replayed(bag, ros_env, children, probe):
    listener = probe({X: SyncError, Y: SyncError})
    process = _replay(
        [bag, "--topics", X, "--start-offset", 0.5, "--rate", 4, "--wait-for-subscribers", 1], ros_env, children
    )
    out = _finish(process)
    assert listener.wait_for(100, timeout=10) == 100
    # Steps 100..199 are logged at or after start + 0.5 s; Y was not asked for.
    assert [raw for _, _, raw in listener.received] == _recorded(bag, X)[100:]
    assert "replay: 100 messages on 1 topics" in out


def test_synthetic_clock_carries_the_log_time_and_sim_time_nodes_follow_it(bag, ros_env, children, probe):
    listener = probe({"/clock": Clock, X: SyncError}, use_sim_time=True)
    process = _replay([bag, "--clock", 50, "--topics", X, "--wait-for-subscribers", 1], ros_env, children)
    out = _finish(process)
    assert "clock synthetic" in out
    listener.wait_for(200 + 45, timeout=10)
    ticks = [deserialize_message(raw, Clock).clock for topic, _, raw in listener.received if topic == "/clock"]
    stamps = np.array([t.sec * 1_000_000_000 + t.nanosec for t in ticks], dtype=np.int64)
    end = T0 + 199 * PERIOD_NS + 1
    # 0.995 s of bag at 50 Hz: ticks at 0, 20, ..., 980 ms of bag time.
    assert len(stamps) == 50
    assert stamps[0] == T0 and stamps[-1] <= end
    assert np.all(np.diff(stamps) == 20_000_000)
    assert listener.node.get_clock().now().nanoseconds == stamps[-1]


def test_clock_of_a_sim_time_bag_is_replayed_as_recorded_and_alone(clock_bag, ros_env, children, probe):
    listener = probe({"/clock": Clock, X: SyncError})
    # --topics leaves /clock out, --clock brings the recorded one back; no synthetic one is added.
    process = _replay(
        [clock_bag, "--clock", "--topics", X, "--rate", 2, "--wait-for-subscribers", 1], ros_env, children
    )
    out = _finish(process)
    assert "clock bag" in out and "replay: 100 messages on 2 topics" in out
    assert listener.wait_for(100, timeout=10) == 100
    stamps = [deserialize_message(raw, Clock).clock for topic, _, raw in listener.received if topic == "/clock"]
    assert [s.sec * 1_000_000_000 + s.nanosec for s in stamps] == [k * 10_000_000 for k in range(50)]


def test_loop_starts_over_until_sigint(bag, ros_env, children, probe):
    listener = probe({Y: SyncError})
    process = _replay([bag, "--loop", "--topics", Y, "--rate", 4, "--wait-for-subscribers", 1], ros_env, children)
    assert listener.wait_for(50) >= 50
    os.kill(process.pid, signal.SIGINT)
    out = _finish(process)
    assert "interrupted" in out
    one_pass = _recorded(bag, Y)
    assert [raw for _, _, raw in listener.received[:50]] == one_pass * 2 + one_pass[:10]


@pytest.mark.parametrize(
    "args, words",
    [
        (["{missing}"], ["no such bag"]),
        (["{bag}", "--rate", "0"], ["--rate", "[0.01, 100]"]),
        (["{bag}", "--topics", "/nope"], ["/nope", X]),
        (["{bag}", "--start-offset", "5"], ["--start-offset", "lasts only 0.995 s"]),
        (["{bag}", "--clock", "0.5"], ["--clock", "Hz"]),
    ],
)
def test_bad_input_is_one_error_line_and_exit_2(bag, tmp_path, args, words):
    argv = [a.format(bag=bag, missing=tmp_path / "missing") for a in args]
    done = subprocess.run(
        [sys.executable, "-m", "sync_tools.bag.replay", *argv], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 2
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("replay: error:") and all(w in last for w in words), done.stderr
