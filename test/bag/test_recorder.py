"""The recorder node live: a publisher in another process, the recorder ended by a signal."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from sync_tools.bag.reader import bag_info, decode, read_messages

PUBLISHER = Path(__file__).with_name("sync_error_publisher.py")
SYNC_TYPE = "sync_msgs/msg/SyncError"
# Another pytest session (CI, a colleague) may use the same domain at the same time; topics of
# our own keep its messages out of what we assert on.
SUFFIX = f"_{os.getpid()}"


def _start_recorder(args, env, children):
    recorder = subprocess.Popen(
        [sys.executable, "-m", "sync_tools.bag.recorder", *map(str, args)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    children.append(recorder)
    return recorder


def _publish(topic, count, env, children):
    """Run the publisher child to completion: it waits for the recorder's subscription itself."""
    publisher = subprocess.Popen(
        [sys.executable, str(PUBLISHER), topic, str(count)], env=env, stdout=subprocess.PIPE, text=True
    )
    children.append(publisher)
    out, _ = publisher.communicate(timeout=40)
    assert publisher.returncode == 0, f"publisher failed: {out}"


def _stop_recorder(recorder, sig) -> str:
    """Signal the recorder by PID; it must close the bag and exit 0. Returns its output."""
    assert recorder.poll() is None, recorder.communicate()[0]
    os.kill(recorder.pid, sig)
    out, _ = recorder.communicate(timeout=15)
    assert recorder.returncode == 0, out
    return out


def _steps(bag, topic):
    return [decode(type_name, raw).step for _, type_name, _, raw in read_messages(bag, [topic])]


def test_records_every_discovered_topic_and_closes_on_sigint(tmp_path, ros_env, children):
    bag = tmp_path / "all"
    recorder = _start_recorder(["-o", bag], ros_env, children)
    topic = "/sync_test" + SUFFIX
    _publish(topic, 2000, ros_env, children)
    out = _stop_recorder(recorder, signal.SIGINT)

    assert re.search(rf"recorder: \d+ messages on \d+ topics -> {re.escape(str(bag))}", out), out
    assert _steps(bag, topic) == list(range(2000))
    info = bag_info(bag)
    assert info["complete"] is True
    assert info["topics"][topic] == {"type": SYNC_TYPE, "message_count": 2000}
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in metadata["topics_with_message_count"]}
    assert topics[topic]["offered_qos_profiles"][0]["reliability"] == "reliable"


def test_topics_file_subscribes_up_front_and_closes_on_sigterm(tmp_path, ros_env, children):
    bag, topics_file, ready = tmp_path / "preset", tmp_path / "topics.yaml", tmp_path / "ready"
    topic = "/sync_early" + SUFFIX
    topics_file.write_text(yaml.safe_dump([{"name": topic, "type": SYNC_TYPE}]))
    recorder = _start_recorder(["-o", bag, "--topics-file", topics_file, "--ready-file", ready], ros_env, children)
    deadline = time.monotonic() + 10
    while not ready.exists():
        assert recorder.poll() is None, recorder.communicate()[0]
        assert time.monotonic() < deadline, "recorder wrote no ready file"
        time.sleep(0.02)
    assert ready.read_text() == f"{topic}\n"

    _publish(topic, 500, ros_env, children)
    _stop_recorder(recorder, signal.SIGTERM)

    assert _steps(bag, topic) == list(range(500))
    assert set(bag_info(bag)["topics"]) == {topic}
