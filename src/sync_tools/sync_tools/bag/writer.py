"""Write rosbag2 bags (storage `mcap`, profile `ros2`) from raw CDR messages.

There is no rosbag2 on PyPI, so the writer reproduces, on the `mcap` library, what Jazzy's
`rosbag2_storage_mcap` writes: `<dirname>_0.mcap`, then `_1`, `_2`, ... when split by size or
duration, with zstd-compressed chunks (lz4 or none on request), a `ros2msg` schema per type, a
`cdr` channel per topic carrying the offered QoS and the type hash, a `rosbag2` metadata record,
and metadata.yaml.
"""

import functools
import io
import json
import re
from collections.abc import Iterable
from pathlib import Path

from ament_index_python import get_package_share_directory
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from .metadata import FileStats, TopicStats, bag_metadata, dump_yaml, qos_dict, qos_yaml, write_metadata_file

# rosbag2_storage_mcap's default chunk size.
DEFAULT_CHUNK_SIZE = 768 * 1024
# Chunk compressions the mcap library writes (lz4 needs the `lz4` module, which mcap depends on).
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
LIBRARY = f"sync_tools.bag; {LIBRARY_IDENTIFIER}"

# The field-type pattern and primitive set of rosbag2's LocalMessageDefinitionSource, so that our
# schema texts are byte-identical to the ones `ros2 bag record` writes.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
    }
)
_DELIMITER = "=" * 80


def _split_type(type_name: str):
    """("pkg", "Type") from "pkg/msg/Type" or "pkg/Type"."""
    parts = type_name.split("/")
    if len(parts) == 2 or (len(parts) == 3 and parts[1] == "msg"):
        return parts[0], parts[-1]
    raise ValueError(f"not a message type name: {type_name!r}")


def _msg_file(type_name: str, suffix: str) -> Path:
    package, name = _split_type(type_name)
    return Path(get_package_share_directory(package)) / "msg" / f"{name}{suffix}"


def _dependencies(text: str, package: str) -> list[str]:
    """The message types a .msg text uses, as `pkg/Type`, sorted like rosbag2's std::set."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type not in _PRIMITIVES:
            found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


@functools.cache
def message_definition(type_name: str) -> str:
    """The `ros2msg` schema text of a type: its .msg text, then each dependency's.

    Dependencies are appended depth first, each once, after a line of 80 '=' and `MSG: pkg/Type`.
    """
    seen = set()

    def expand(name: str) -> str:
        text = _msg_file(name, ".msg").read_text()
        for dependency in _dependencies(text, _split_type(name)[0]):
            if dependency not in seen:
                seen.add(dependency)
                text += f"\n{_DELIMITER}\nMSG: {dependency}\n" + expand(dependency)
        return text

    return expand(type_name)


@functools.cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type hash rosidl generated for a message type, from share/<pkg>/msg/<T>.json."""
    package, name = _split_type(type_name)
    full_name = f"{package}/msg/{name}"
    path = _msg_file(type_name, ".json")
    for entry in json.loads(path.read_text())["type_hashes"]:
        if entry["type_name"] == full_name:
            return entry["hash_string"]
    raise ValueError(f"no type hash for {full_name} in {path}")


class _FlushingFile(io.BufferedWriter):
    """A file that passes every write straight to the OS.

    The mcap writer only writes whole records, a finished chunk and then its message index, so the
    file on disk always holds every completed chunk, and a SIGKILL loses only the chunk that was
    still being built in memory.
    """

    def write(self, data) -> int:
        """Write `data` and flush it to the OS; the bytes written."""
        written = super().write(data)
        self.flush()
        return written


class McapFile:
    """A crash-safe MCAP file with the `ros2` profile and zstd-compressed chunks.

    `writer` is the mcap library's Writer; `close` ends the file the way rosbag2 does.
    """

    def __init__(self, path: Path, chunk_size_bytes: int = DEFAULT_CHUNK_SIZE, compression: str = "zstd"):
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression {compression!r}: allowed are {', '.join(COMPRESSIONS)}")
        self._stream = _FlushingFile(io.FileIO(path, "wb"))
        self.writer = Writer(self._stream, chunk_size=chunk_size_bytes, compression=COMPRESSIONS[compression])
        self.writer.start(profile="ros2", library=LIBRARY)

    @property
    def size_bytes(self) -> int:
        """Bytes on disk so far: every completed chunk; the one being built is still in memory."""
        return self._stream.tell()

    def close(self, metadata: dict) -> None:
        """Write the `rosbag2` metadata record and the summary, then close the file."""
        self.writer.flush()
        self.writer.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(metadata)})
        self.writer.finish()
        self._stream.close()


class BagWriter:
    """A rosbag2 bag directory being written: add topics, write raw CDR messages, close.

    `max_bag_size_bytes` and `max_bag_duration_ns`, 0 for no limit, split the bag like `ros2 bag
    record -b` and `-d`: once the current file reaches the size, counted in completed chunks, or its
    first message is that much older than the next, the file is finished and `<dirname>_<i+1>.mcap`
    begins, with every topic registered again so that each file reads on its own. Not thread-safe:
    call it from one thread, the recorder's executor thread.
    """

    def __init__(
        self,
        directory: Path,
        chunk_size_bytes: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
        max_bag_size_bytes: int = 0,
        max_bag_duration_ns: int = 0,
    ):
        directory = Path(directory)
        if directory.exists() and any(directory.iterdir()):
            raise ValueError(f"bag directory {directory} already exists and is not empty")
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression {compression!r}: allowed are {', '.join(COMPRESSIONS)}")
        if max_bag_size_bytes < 0 or max_bag_duration_ns < 0:
            raise ValueError("split limits must be >= 0 (0 = no split)")
        directory.mkdir(parents=True, exist_ok=True)
        self.directory = directory
        self._chunk_size = chunk_size_bytes
        self._compression = compression
        self._max_size = max_bag_size_bytes
        self._max_duration = max_bag_duration_ns
        self._topics: dict[str, TopicStats] = {}
        # Per topic [channel id, message count]: one dict lookup per message on the hot path.
        self._channels: dict[str, list] = {}
        self._files: list[FileStats] = []
        self._closed = False
        self._open_file()

    def _open_file(self) -> None:
        self.path = self.directory / f"{self.directory.name}_{len(self._files)}.mcap"
        self._file = McapFile(self.path, self._chunk_size, self._compression)
        self._mcap = self._file.writer
        self._schema_ids: dict[str, int] = {}
        # Messages, first and last log time of the current file.
        self._file_count = 0
        self._start_ns: int | None = None
        self._end_ns = 0
        for topic in self._topics.values():
            self._channels[topic.name][0] = self._register(topic)

    def _register(self, topic: TopicStats) -> int:
        """The channel id of a topic in the current file, its schema registered first, once."""
        if topic.type not in self._schema_ids:
            self._schema_ids[topic.type] = self._mcap.register_schema(
                name=topic.type, encoding="ros2msg", data=message_definition(topic.type).encode()
            )
        return self._mcap.register_channel(
            topic=topic.name,
            message_encoding="cdr",
            schema_id=self._schema_ids[topic.type],
            metadata={"offered_qos_profiles": qos_yaml(topic.offered_qos_profiles), "topic_type_hash": topic.type_hash},
        )

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def add_topic(self, name: str, type_name: str, offered_qos: Iterable = ()) -> None:
        """Register a topic of a message type such as "sync_msgs/msg/SyncError".

        `offered_qos` lists the publishers' QoS, as rclpy QoSProfiles or v9 dicts
        (`metadata.qos_dict`); replay tools use it to choose the publisher's QoS.
        """
        if name in self._topics:
            raise ValueError(f"topic {name} was already added")
        topic = TopicStats(name, type_name, [qos_dict(p) for p in offered_qos], type_hash(type_name))
        self._channels[name] = [self._register(topic), 0]
        self._topics[name] = topic

    def has_topic(self, name: str) -> bool:
        """Whether topic `name` was added."""
        return name in self._topics

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Append one serialized message: CDR with its 4-byte header, as rclpy gives it."""
        try:
            channel = self._channels[topic]
        except KeyError:
            raise ValueError(f"topic {topic} was not added to the bag") from None
        if self._file_count and (
            (self._max_size and self._file.size_bytes >= self._max_size)
            or (self._max_duration and log_time_ns - self._start_ns >= self._max_duration)
        ):
            self._finish_file()
            self._open_file()
        self._mcap.add_message(channel[0], log_time_ns, data, publish_time_ns)
        channel[1] += 1
        self._file_count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if log_time_ns > self._end_ns:
            self._end_ns = log_time_ns

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(channel[1] for channel in self._channels.values())

    @property
    def topic_count(self) -> int:
        """Topics added so far."""
        return len(self._topics)

    @property
    def files(self) -> list[Path]:
        """The bag's .mcap files so far, the one being written last."""
        return [self.directory / f.path for f in self._files] + [self.path]

    def flush(self) -> None:
        """End the current chunk now and hand it to the OS, so a crash cannot lose it."""
        self._mcap.flush()

    def _metadata(self, files: list[FileStats]) -> dict:
        for name, channel in self._channels.items():
            self._topics[name].message_count = channel[1]
        return bag_metadata(self._topics.values(), files)

    def _finish_file(self) -> None:
        """End the current file with its summary; its `rosbag2` record describes the bag so far."""
        count = self._file_count
        self._files.append(
            FileStats(self.path.name, self._start_ns if count else 0, self._end_ns if count else 0, count)
        )
        self._file.close(self._metadata(self._files))

    def close(self) -> None:
        """Finish the MCAP with its summary, statistics and `rosbag2` record, and write metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        self._finish_file()
        write_metadata_file(self.directory, self._metadata(self._files))
