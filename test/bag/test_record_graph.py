"""Recording live graphs: a 6-agent lockstep run loses no message, and its replay re-records equal."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from sync_msgs.msg import NodeStatus

from sync_bench.bench import ring_scenario
from sync_control.ros.convert import stamp_ns
from sync_control.ros.names import CLOCK_TOPIC, RING_TOPIC, SCENARIO_TOPIC
from sync_tools.bag.reader import bag_info, decode, read_messages, scan_metadata
from sync_tools.rundir import recorded_run_dir
from sync_tools.runs import load_bag

N = 6
STEPS = 800
PER_STEP = ("state", "sync_error", "command")
DT_NS = 250_000  # the Ch.3 scenario's period: a DesiredState block of 16 covers 4 ms
# How far apart (recorded log time) two messages of different topics may be and still arrive swapped.
REORDER_WINDOW_NS = 1_000_000
# Replay at half speed: the recorder (one Python thread) must keep up for its receipt times to
# keep the order across topics; behind, it takes each topic's backlog in turn.
RATE = 0.5
STATUS_TOPICS = ["/sim/status", "/planner/status"] + [f"/agent_{i}/controller/status" for i in range(1, N + 1)]


@pytest.fixture(scope="module")
def ring6(tmp_path_factory, ros_env):
    """A lockstep run of the n = 6 ring (bench's scenario), recorded by launch --record."""
    root = tmp_path_factory.mktemp("ring6")
    scenario = root / "ring6.yaml"
    scenario.write_text(yaml.safe_dump(ring_scenario(N, STEPS)))
    bag = root / "run"
    done = subprocess.run(
        [sys.executable, "-m", "sync_tools.launch", str(scenario), "--record", str(bag)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return bag


def test_six_agent_lockstep_run_records_every_published_message(ring6):
    counts = {topic: t["message_count"] for topic, t in bag_info(ring6)["topics"].items()}
    per_step = [f"/agent_{i}/{kind}" for i in range(1, N + 1) for kind in PER_STEP]
    # Each step the sim publishes n states, each agent its SyncError and its command; every 4th
    # step (1 ms) the sim publishes /clock; the planner a DesiredState per agent and block of steps:
    # every one of them is in the bag, and the blocks cover every step once, in order.
    assert {t: counts.get(t) for t in per_step} == {t: STEPS for t in per_step}
    clocks = [decode(type_name, raw).clock for _, type_name, _, raw in read_messages(ring6, [CLOCK_TOPIC])]
    assert [stamp_ns(c) // DT_NS for c in clocks] == list(range(0, STEPS, 4))
    for i in range(1, N + 1):
        steps = [
            decode(type_name, raw).step for _, type_name, _, raw in read_messages(ring6, [f"/agent_{i}/sync_error"])
        ]
        assert steps == list(range(STEPS))
        blocks = [decode(type_name, raw) for _, type_name, _, raw in read_messages(ring6, [f"/agent_{i}/desired"])]
        covered = [stamp_ns(b.header.stamp) // DT_NS + j for b in blocks for j in range(b.steps)]
        assert covered == list(range(STEPS)) and max(b.steps for b in blocks) == 16
        assert all(len(b.x) == b.steps for b in blocks)
    # Latched, published once: the ring and the scenario, whose only samples predate the recorder's match.
    assert counts[RING_TOPIC] == 1 and counts[SCENARIO_TOPIC] == 1
    # Latched node statuses: DDS keeps only the newest for a late reader, so a STARTING sent
    # before the recorder matched may be missing; every node's final DONE is there.
    assert sorted(t for t in counts if t.endswith("/status")) == sorted(STATUS_TOPICS)
    for topic in STATUS_TOPICS:
        states = [decode(type_name, raw).state for _, type_name, _, raw in read_messages(ring6, [topic])]
        assert 1 <= len(states) <= 5 and states[-1] == NodeStatus.DONE, (topic, states)
    desired = sum(counts[f"/agent_{i}/desired"] for i in range(1, N + 1))
    assert desired < N * STEPS / 10
    assert sum(counts.values()) == 3 * N * STEPS + STEPS // 4 + desired + 2 + sum(counts[t] for t in STATUS_TOPICS)


def _cross_topic_lateness(original, copy) -> np.ndarray:
    """For each message of `copy` (in its order), how much older in the original recording it is
    than the newest original message already seen in `copy` (0 where the order is kept).

    Messages are matched per topic by position, which the per-topic comparison checks first.
    """
    positions = {}
    for index, (topic, _, _, _) in enumerate(original):
        positions.setdefault(topic, []).append(index)
    taken = {topic: 0 for topic in positions}
    order = []
    for topic, _, _, _ in copy:
        order.append(positions[topic][taken[topic]])
        taken[topic] += 1
    times = np.array([t for _, _, t, _ in original], dtype=np.int64)[order]
    return np.maximum.accumulate(times) - times


def _qos(metadata):
    """Per topic, the (history, depth, reliability, durability) its publishers offered."""
    return {
        entry["topic_metadata"]["name"]: [
            (p["history"], p["depth"], p["reliability"], p["durability"])
            for p in entry["topic_metadata"]["offered_qos_profiles"]
        ]
        for entry in metadata["topics_with_message_count"]
    }


def test_replay_re_recorded_gives_the_same_messages_in_the_same_order_with_the_same_bytes(
    ring6, ros_env, children, tmp_path
):
    again, ready = tmp_path / "again", tmp_path / "recorder.ready"
    # record.sh's recorder in its default mode: every topic it discovers, with the offered QoS.
    recorder = subprocess.Popen(
        [sys.executable, "-m", "sync_tools.bag.recorder", "-o", str(again), "--ready-file", str(ready)],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    children.append(recorder)
    deadline = time.monotonic() + 30
    while not ready.exists():
        assert recorder.poll() is None and time.monotonic() < deadline, "the recorder did not start"
        time.sleep(0.02)
    replay = subprocess.Popen(
        [sys.executable, "-m", "sync_tools.bag.replay", str(ring6), "--rate", str(RATE), "--wait-for-subscribers", "1"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    children.append(replay)
    out, err = replay.communicate(timeout=600)
    assert replay.returncode == 0, err
    recorder.send_signal(signal.SIGINT)
    log, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, log

    original = list(read_messages(ring6))
    topics = {topic for topic, _, _, _ in original}
    copy = [m for m in read_messages(again) if m[0] in topics]
    assert len(copy) == len(original)
    for topic in sorted(topics):
        assert [raw for t, _, _, raw in copy if t == topic] == [raw for t, _, _, raw in original if t == topic], topic
    # Across topics: the replay publishes in the recorded order from one thread, but each topic
    # is its own DDS reader in the recorder, so two messages sent microseconds apart on different
    # topics may arrive swapped. Every message must come after all those recorded more than
    # REORDER_WINDOW_NS before it.
    lateness = _cross_topic_lateness(original, copy)
    assert lateness.max() <= REORDER_WINDOW_NS, (np.count_nonzero(lateness), lateness.max())

    # Replayed with the recorded QoS, and recorded again with what the replay offered.
    first, _ = scan_metadata(ring6)
    second, _ = scan_metadata(again)
    assert {t: q for t, q in _qos(second).items() if t in topics} == _qos(first)
    # DDS discovery carries no history or depth: recorded as unknown / 0, as rosbag2 records them.
    assert _qos(first)[CLOCK_TOPIC] == [("unknown", 0, "reliable", "volatile")]
    assert _qos(first)["/sim/status"] == [("unknown", 0, "reliable", "transient_local")]

    # Recorded timing kept at the rate (a wide band: this machine is shared and loaded).
    span = (original[-1][2] - original[0][2]) * 1e-9 / RATE
    replayed = (copy[-1][2] - copy[0][2]) * 1e-9
    assert 0.9 * span < replayed < 1.5 * span + 0.5, (span, replayed)
    assert f"replay: {len(original)} messages on {len(topics)} topics" in out

    # The re-recorded bag has no run directory beside it: it knows its scenario, and so its units,
    # from the /scenario the planner latched into the first bag.
    first_run, copy_run = load_bag(ring6), load_bag(again)
    assert not recorded_run_dir(again).exists()
    assert copy_run.scenario == first_run.scenario and copy_run.scenario["name"] == "ch3_tracking_sync"
    assert copy_run.unit == first_run.unit == "rad"
    assert np.array_equal(copy_run.run.e, first_run.run.e)
