"""Write rosbag2 bags (storage `mcap`, profile `ros2`) from raw CDR messages.

There is no rosbag2 on PyPI, so this reproduces what Jazzy's `rosbag2_storage_mcap` writes: one
`<dirname>_0.mcap` with zstd-compressed chunks, a `ros2msg` schema per type, a `cdr` channel per
topic carrying the offered QoS and the type hash, a `rosbag2` metadata record, and metadata.yaml.
"""

import functools
import io
import json
import re
from pathlib import Path
from typing import Dict, Iterable, List

from ament_index_python import get_package_share_directory
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from .metadata import (FileStats, TopicStats, bag_metadata, dump_yaml, qos_dict, qos_yaml,
                       write_metadata_file)

# rosbag2_storage_mcap's default chunk size.
DEFAULT_CHUNK_SIZE = 768 * 1024
LIBRARY = f"sync_tools.bag; {LIBRARY_IDENTIFIER}"

# The field-type pattern and primitive set of rosbag2's LocalMessageDefinitionSource, so that our
# schema texts are byte-identical to the ones `ros2 bag record` writes.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string"})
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


def _dependencies(text: str, package: str) -> List[str]:
    """The message types a .msg text uses, as `pkg/Type`, sorted like rosbag2's std::set."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type not in _PRIMITIVES:
            found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


@functools.lru_cache(maxsize=None)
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


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type hash rosidl generated for a message type (from share/<pkg>/msg/<T>.json)."""
    package, name = _split_type(type_name)
    full_name = f"{package}/msg/{name}"
    path = _msg_file(type_name, ".json")
    for entry in json.loads(path.read_text())["type_hashes"]:
        if entry["type_name"] == full_name:
            return entry["hash_string"]
    raise ValueError(f"no type hash for {full_name} in {path}")


class _FlushingFile(io.BufferedWriter):
    """A file that passes every write straight to the OS.

    The mcap writer only writes whole records (a finished chunk, then its message index), so the
    file on disk always holds every completed chunk, and a SIGKILL loses only the chunk that was
    still being built in memory.
    """

    def write(self, data) -> int:
        written = super().write(data)
        self.flush()
        return written


class McapFile:
    """A crash-safe MCAP file with the `ros2` profile and zstd-compressed chunks.

    `writer` is the mcap library's Writer; `close` ends the file the way rosbag2 does.
    """

    def __init__(self, path: Path, chunk_size_bytes: int = DEFAULT_CHUNK_SIZE):
        self._stream = _FlushingFile(io.FileIO(path, "wb"))
        self.writer = Writer(self._stream, chunk_size=chunk_size_bytes,
                             compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library=LIBRARY)

    def close(self, metadata: dict) -> None:
        """Write the `rosbag2` metadata record and the summary, then close the file."""
        self.writer.flush()
        self.writer.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(metadata)})
        self.writer.finish()
        self._stream.close()


class BagWriter:
    """A rosbag2 bag directory being written: add topics, write raw CDR messages, close.

    Not thread-safe: call it from one thread (the recorder's executor thread).
    """

    def __init__(self, directory: Path, chunk_size_bytes: int = DEFAULT_CHUNK_SIZE):
        directory = Path(directory)
        if directory.exists() and any(directory.iterdir()):
            raise ValueError(f"bag directory {directory} already exists and is not empty")
        directory.mkdir(parents=True, exist_ok=True)
        self.directory = directory
        self.path = directory / f"{directory.name}_0.mcap"
        self._file = McapFile(self.path, chunk_size_bytes)
        self._mcap = self._file.writer
        self._schema_ids: Dict[str, int] = {}
        self._topics: Dict[str, TopicStats] = {}
        # Per topic [channel id, message count]: one dict lookup per message on the hot path.
        self._channels: Dict[str, list] = {}
        self._start_ns = 2**63
        self._end_ns = 0
        self._closed = False

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def add_topic(self, name: str, type_name: str, offered_qos: Iterable = ()) -> None:
        """Register a topic of a message type (e.g. "sync_msgs/msg/SyncError").

        `offered_qos` lists the publishers' QoS, as rclpy QoSProfiles or v9 dicts (see
        `metadata.qos_dict`); replay tools use it to choose the publisher's QoS.
        """
        if name in self._topics:
            raise ValueError(f"topic {name} was already added")
        profiles = [qos_dict(p) for p in offered_qos]
        digest = type_hash(type_name)
        if type_name not in self._schema_ids:
            self._schema_ids[type_name] = self._mcap.register_schema(
                name=type_name, encoding="ros2msg",
                data=message_definition(type_name).encode())
        channel_id = self._mcap.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schema_ids[type_name],
            metadata={"offered_qos_profiles": qos_yaml(profiles), "topic_type_hash": digest})
        self._topics[name] = TopicStats(name, type_name, profiles, digest)
        self._channels[name] = [channel_id, 0]

    def has_topic(self, name: str) -> bool:
        return name in self._topics

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Append one serialized message (CDR with its 4-byte header, as rclpy gives it)."""
        try:
            channel = self._channels[topic]
        except KeyError:
            raise ValueError(f"topic {topic} was not added to the bag") from None
        self._mcap.add_message(channel[0], log_time_ns, data, publish_time_ns)
        channel[1] += 1
        if log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if log_time_ns > self._end_ns:
            self._end_ns = log_time_ns

    @property
    def message_count(self) -> int:
        return sum(channel[1] for channel in self._channels.values())

    @property
    def topic_count(self) -> int:
        return len(self._topics)

    def flush(self) -> None:
        """End the current chunk now and hand it to the OS, so a crash cannot lose it."""
        self._mcap.flush()

    def close(self) -> None:
        """Finish the MCAP (summary, statistics, `rosbag2` record) and write metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        for name, channel in self._channels.items():
            self._topics[name].message_count = channel[1]
        count = self.message_count
        start_ns, end_ns = (self._start_ns, self._end_ns) if count else (0, 0)
        file_stats = FileStats(self.path.name, start_ns, end_ns, count)
        metadata = bag_metadata(self._topics.values(), [file_stats])
        self._file.close(metadata)
        write_metadata_file(self.directory, metadata)
