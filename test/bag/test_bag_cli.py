"""Split and compressed bags read by rosbags and mcap_ros2; `bag.sh info` and `bag.sh reindex`."""

import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from sync_msgs.msg import SyncError

from sync_tools.bag.cli import format_size, format_time_point
from sync_tools.bag.reader import decode, read_messages
from sync_tools.bag.writer import BagWriter

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

KILLED_WRITER = Path(__file__).with_name("killed_writer.py")
SYNC_TYPE = "sync_msgs/msg/SyncError"
T0 = 1_700_000_000_000_000_000
PERIOD_NS = 1_000_000


def _write(directory, count, **options):
    """`count` SyncErrors on /a (steps 0..count-1) 1 ms apart, every third one also on /b."""
    with BagWriter(directory, chunk_size_bytes=4096, **options) as bag:
        bag.add_topic("/a", SYNC_TYPE)
        bag.add_topic("/b", SYNC_TYPE)
        for step in range(count):
            data = serialize_message(
                SyncError(agent=1, step=step, e=[0.5 * step], w=[1.0], w_dot=[0.0], eps=[0.0], z=[0.0])
            )
            t = T0 + step * PERIOD_NS
            bag.write("/a", data, t, t)
            if step % 3 == 0:
                bag.write("/b", data, t + 1, t + 1)
    return directory


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "sync_tools.bag.cli", *map(str, args)], capture_output=True, text=True, timeout=60
    )


def _metadata(directory):
    return yaml.safe_load((directory / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def test_split_by_size_gives_files_that_read_alone_and_together(tmp_path):
    directory = _write(tmp_path / "split", 3000, max_bag_size_bytes=16 * 1024)
    metadata = _metadata(directory)
    files = metadata["relative_file_paths"]
    assert len(files) >= 3
    assert files == [f"split_{i}.mcap" for i in range(len(files))]
    assert sum(f["message_count"] for f in metadata["files"]) == metadata["message_count"] == 4000
    # Each file ends at about the limit: the chunk that crossed it is the last one.
    for path in files[:-1]:
        assert 16 * 1024 <= (directory / path).stat().st_size <= 16 * 1024 + 8 * 1024
    # Every file stands alone (its own schemas and channels) ...
    per_file = [len(list(read_ros2_messages(str(directory / path)))) for path in files]
    assert per_file == [f["message_count"] for f in metadata["files"]]
    # ... and together they are the whole bag in log-time order.
    with Reader(directory) as reader:
        assert reader.message_count == 4000
        steps = [decode(SYNC_TYPE, raw).step for c, _, raw in reader.messages() if c.topic == "/a"]
    assert steps == list(range(3000))
    assert [decode(t, raw).step for _, t, _, raw in read_messages(directory, "/b")] == list(range(0, 3000, 3))


def test_split_by_duration_starts_a_file_every_interval(tmp_path):
    directory = _write(tmp_path / "minutes", 1000, max_bag_duration_ns=250 * PERIOD_NS)
    metadata = _metadata(directory)
    # File i holds steps 250 i .. 250 i + 249 of /a and those of them divisible by 3 of /b.
    expected = [250 + sum(1 for s in range(250 * i, 250 * i + 250) if s % 3 == 0) for i in range(4)]
    assert [f["message_count"] for f in metadata["files"]] == expected
    for f in metadata["files"]:
        assert f["duration"]["nanoseconds"] < 250 * PERIOD_NS


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_chunk_compression_choice_is_written_and_read_back(tmp_path, compression):
    directory = _write(tmp_path / compression, 500, compression=compression)
    with open(directory / f"{compression}_0.mcap", "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {"" if compression == "none" else "lz4"}
    with AnyReader([directory], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        steps = [reader.deserialize(raw, c.msgtype).step for c, _, raw in reader.messages() if c.topic == "/a"]
    assert steps == list(range(500))


def test_info_prints_what_ros2_bag_info_prints(tmp_path):
    directory = _write(tmp_path / "info", 1500, max_bag_size_bytes=16 * 1024)
    done = _cli("info", directory)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    lines = done.stdout.split("\n")
    files = _metadata(directory)["relative_file_paths"]
    size = sum(p.stat().st_size for p in directory.iterdir())
    end = T0 + 1499 * PERIOD_NS + 1  # the last /b message is logged 1 ns after step 1499's /a
    assert lines[0] == ""
    assert lines[1] == f"Files:             {files[0]}"
    assert lines[2 : 1 + len(files)] == [" " * 19 + f for f in files[1:]]
    rest = lines[1 + len(files) :]
    assert rest[:9] == [
        f"Bag size:          {format_size(size)}",
        "Storage id:        mcap",
        "ROS Distro:        jazzy",
        "Duration:          1.499s",
        f"Start:             {format_time_point(T0)}",
        f"End:               {format_time_point(end)}",
        "Messages:          2000",
        f"Topic information: Topic: /a | Type: {SYNC_TYPE} | Count: 1500 | Serialization Format: cdr",
        f"                   Topic: /b | Type: {SYNC_TYPE} | Count: 500 | Serialization Format: cdr",
    ]
    assert rest[9:] == ["Service:           0", "Service information: ", ""]


def test_time_and_size_formats_follow_rosbag2():
    assert format_size(512) == "512 B"
    assert format_size(1536) == "1.5 KiB"
    assert format_size(3 * 1024**3) == "3.0 GiB"
    # Milliseconds unpadded, as rosbag2's std::to_string prints them; local time like put_time.
    local = time.localtime(1_700_000_000)
    expected_day = time.strftime("%b ", local) + f"{local.tm_mday:2d}" + time.strftime(" %Y %H:%M:%S", local)
    assert format_time_point(1_700_000_000_005_000_000) == f"{expected_day}.5 (1700000000.5)"


def test_killed_bag_info_warns_and_reindex_rebuilds_the_metadata(tmp_path):
    directory = tmp_path / "killed"
    writer = subprocess.Popen(
        [sys.executable, str(KILLED_WRITER), str(directory), "4096", "3000"], stdout=subprocess.PIPE, text=True
    )
    try:
        assert writer.stdout.readline().startswith("wrote 3000")
    finally:
        os.kill(writer.pid, signal.SIGKILL)
        writer.wait(timeout=10)
    info = _cli("info", directory)
    assert info.returncode == 0
    count = int(re.search(r"^Messages: +(\d+)$", info.stdout, re.M).group(1))
    assert count >= 2900
    assert "not closed cleanly" in info.stderr and "reindex" in info.stderr

    done = _cli("reindex", directory)
    assert done.returncode == 0, done.stderr
    assert f"{count} messages in 1 file(s)" in done.stdout
    assert _metadata(directory)["message_count"] == count
    with Reader(directory) as reader:
        assert reader.message_count == count
    assert _cli("info", directory).stderr == ""


def test_reindex_of_a_clean_split_bag_reproduces_its_metadata(tmp_path):
    directory = _write(tmp_path / "again", 2000, max_bag_size_bytes=16 * 1024)
    before = _metadata(directory)
    (directory / "metadata.yaml").unlink()
    assert _cli("reindex", directory).returncode == 0
    assert _metadata(directory) == before


def test_missing_bag_is_one_error_line_and_exit_2(tmp_path):
    for command in ("info", "reindex"):
        done = _cli(command, tmp_path / "nothing")
        assert done.returncode == 2
        assert done.stderr.count("\n") == 1 and "nothing" in done.stderr, done.stderr
