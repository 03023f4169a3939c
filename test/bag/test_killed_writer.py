"""A writer SIGKILLed mid-recording: the completed chunks stay readable, and reindex repairs it."""

import os
import select
import signal
import subprocess
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from sync_tools.bag.reader import bag_info, decode, read_messages, reindex

CHILD = Path(__file__).with_name("killed_writer.py")
CHUNK_SIZE = 4096
REPORT_AFTER = 1000
# A message record in a chunk: opcode, length, channel id, sequence, two times, then the data.
RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8


def _wait_for_line(process: subprocess.Popen, timeout: float) -> str:
    ready, _, _ = select.select([process.stdout], [], [], timeout)
    assert ready, f"no output from the writer within {timeout} s"
    return process.stdout.readline()


def test_killed_writer_keeps_completed_chunks_and_reindex_repairs_the_bag(tmp_path, children):
    directory = tmp_path / "killed"
    writer = subprocess.Popen(
        [sys.executable, str(CHILD), str(directory), str(CHUNK_SIZE), str(REPORT_AFTER)],
        stdout=subprocess.PIPE,
        text=True,
    )
    children.append(writer)
    words = _wait_for_line(writer, timeout=20).split()
    assert words[:2] == ["wrote", str(REPORT_AFTER)]
    os.kill(writer.pid, signal.SIGKILL)
    writer.wait(timeout=5)
    assert not (directory / "metadata.yaml").exists()

    # A chunk ends once it holds more than CHUNK_SIZE bytes, so at most this many messages were
    # still in memory when the REPORT_AFTER-th was written.
    per_chunk = CHUNK_SIZE // (RECORD_OVERHEAD + int(words[3])) + 1
    assert REPORT_AFTER > 5 * per_chunk, "the test must cover several chunks"

    steps = [decode(type_name, raw).step for _, type_name, _, raw in read_messages(directory)]
    assert len(steps) >= REPORT_AFTER - per_chunk
    assert steps == list(range(len(steps)))
    info = bag_info(directory)
    assert info["complete"] is False and info["message_count"] == len(steps)

    metadata = reindex(directory)
    assert metadata == directory / "metadata.yaml"
    assert bag_info(directory)["complete"] is True
    with Reader(directory) as reader:
        assert reader.message_count == len(steps)
        assert [c.msgtype for c in reader.connections] == ["sync_msgs/msg/SyncError"]
    with AnyReader([directory], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        got = [reader.deserialize(raw, c.msgtype).step for c, _, raw in reader.messages()]
    assert got == steps
