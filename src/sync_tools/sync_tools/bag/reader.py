"""Read rosbag2 MCAP bags, including ones whose recorder was killed, and repair their metadata.

A bag is complete when its .mcap ends with a summary and its directory has metadata.yaml. A
SIGKILLed recorder leaves neither: the .mcap stops after its last completed chunk, possibly with
a torn record behind it. `read_messages` and `bag_info` then read the file sequentially up to the
last complete record; `reindex` finishes such files and rebuilds metadata.yaml, after which
rosbags and `ros2 bag` open the bag again.
"""

import functools
import heapq
import importlib
import io
import struct
from collections.abc import Callable, Iterable, Iterator
from operator import itemgetter
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rclpy._rclpy_pybind11 import RMWError
from rclpy.serialization import deserialize_message
from zstandard import ZstdError

from .metadata import (
    METADATA_FILE,
    FileStats,
    TopicStats,
    bag_metadata,
    cut_short,
    parse_qos_yaml,
    read_custom_data,
    read_metadata_file,
    write_metadata_file,
)
from .writer import McapFile

MessageRecord = tuple[str, str, int, bytes]

_MAGIC = b"\x89MCAP0\r\n"
# What the mcap library raises on a record cut short: a read past the end, a length or CRC made
# of garbage, a half-written compressed chunk.
_TORN_RECORD = (McapError, struct.error, ValueError, ZstdError)


def _split_index(path: Path) -> tuple[int, str]:
    """Sort key of a bag's files: the split number of `<name>_<i>.mcap`, so _10 follows _9."""
    stem, _, index = path.stem.rpartition("_")
    return (int(index), stem) if index.isdigit() else (-1, path.stem)


def _directory_files(bag_dir: Path) -> list[Path]:
    if not bag_dir.is_dir():
        raise FileNotFoundError(f"{bag_dir}: no such bag directory or .mcap file")
    paths = sorted(bag_dir.glob("*.mcap"), key=_split_index)
    if not paths:
        raise FileNotFoundError(f"no .mcap files in {bag_dir}")
    return paths


def mcap_files(bag: str | Path) -> list[Path]:
    """The .mcap files of a bag directory, from metadata.yaml if present, or the file itself."""
    bag = Path(bag)
    if bag.is_file():
        return [bag]
    if (bag / METADATA_FILE).exists():
        paths = [bag / p for p in read_metadata_file(bag)["relative_file_paths"]]
        if paths:
            return paths
    return _directory_files(bag)


def _summary(stream) -> SeekingReader | None:
    """A seeking reader over a file whose summary, its indexes and statistics, is intact; else None."""
    stream.seek(0, io.SEEK_END)
    if stream.tell() < 2 * len(_MAGIC):
        return None
    stream.seek(-len(_MAGIC), io.SEEK_END)
    if stream.read(len(_MAGIC)) != _MAGIC:
        return None
    stream.seek(0)
    try:
        reader = SeekingReader(stream)
        summary = reader.get_summary()
    except _TORN_RECORD:
        return None
    return reader if summary is not None and summary.statistics is not None else None


def _complete_records(stream) -> Iterator:
    """The file's records in file order, stopping quietly before the first torn one."""
    stream.seek(0)
    records = StreamReader(stream).records
    try:
        yield from records
    except _TORN_RECORD:
        return


def _file_records(path: Path, topics: set | None) -> Iterator[tuple[str, Schema | None, int, bytes]]:
    """(topic, schema, log_time_ns, raw CDR bytes) of one .mcap, in log-time order."""
    with open(path, "rb") as stream:
        reader = _summary(stream)
        if reader is not None:
            for schema, channel, message in reader.iter_messages(topics=topics):
                yield channel.topic, schema, message.log_time, message.data
            return
        schemas: dict[int, Schema] = {}
        channels: dict[int, tuple[str, Schema | None]] = {}
        messages = []
        for record in _complete_records(stream):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id))
            elif isinstance(record, Message):
                topic, schema = channels[record.channel_id]
                if topics is None or topic in topics:
                    messages.append((topic, schema, record.log_time, record.data))
    messages.sort(key=itemgetter(2))
    yield from messages


def _records(bag: str | Path, topics: set | None) -> Iterator[tuple[str, Schema | None, int, bytes]]:
    """`_file_records` of every file of a bag, merged in log-time order."""
    files = [_file_records(path, topics) for path in mcap_files(bag)]
    return files[0] if len(files) == 1 else heapq.merge(*files, key=itemgetter(2))


def read_messages(bag: str | Path, topics: Iterable[str] | None = None) -> Iterator[MessageRecord]:
    """(topic, type_name, log_time_ns, raw CDR bytes) of a bag or .mcap file, in log-time order.

    `topics` restricts the result to those topic names. A killed recorder's file has no summary,
    so no index to merge chunks by; it is read whole into memory and sorted.
    """
    if isinstance(topics, str):
        topics = [topics]
    wanted = None if topics is None else set(topics)
    return (
        (topic, schema.name if schema else "", log_time, data)
        for topic, schema, log_time, data in _records(bag, wanted)
    )


@functools.cache
def message_class(type_name: str):
    """The Python class of a message type such as "sync_msgs/msg/SyncError"."""
    try:
        from rosidl_runtime_py.utilities import get_message
    except ImportError:
        parts = type_name.split("/")
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[-1])
    return get_message(type_name)


def decode(type_name: str, raw: bytes):
    """Deserialize a raw CDR message of the given type into its rclpy message object."""
    return deserialize_message(raw, message_class(type_name))


def read_decoded(
    bag: str | Path, keep: Callable[[str], bool] = lambda topic: True
) -> Iterator[tuple[str, str, int, object]]:
    """(topic, type_name, log_time_ns, message) of the topics `keep` accepts, in log-time order.

    Each message is decoded with its type's current definition. In a bag recorded with another
    definition of the type, an older release's, it is decoded with the definition the bag stores,
    and is then a plain namespace of the stored fields, without the fields added since.
    """
    stored: dict[bytes, object] = {}
    for topic, schema, log_time, raw in _records(bag, None):
        if not keep(topic):
            continue
        name = schema.name if schema else ""
        try:
            message = decode(name, raw)
        except RMWError:
            if schema is None:
                raise
            if schema.data not in stored:
                stored[schema.data] = DecoderFactory().decoder_for("cdr", schema)
            message = stored[schema.data](raw)
        yield topic, name, log_time, message


def _topic_stats(channel: Channel, type_name: str) -> TopicStats:
    return TopicStats(
        channel.topic,
        type_name,
        parse_qos_yaml(channel.metadata.get("offered_qos_profiles", "")),
        channel.metadata.get("topic_type_hash", ""),
    )


def _file_stats(path: Path) -> tuple[FileStats, list[TopicStats], bool]:
    """Message span and per-topic counts of one .mcap, and whether its summary is intact."""
    with open(path, "rb") as stream:
        reader = _summary(stream)
        if reader is not None:
            summary = reader.get_summary()
            statistics = summary.statistics
            topics = []
            for channel_id, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                topic = _topic_stats(channel, schema.name if schema else "")
                topic.message_count = statistics.channel_message_counts.get(channel_id, 0)
                topics.append(topic)
            file = FileStats(
                path.name, statistics.message_start_time, statistics.message_end_time, statistics.message_count
            )
            return file, topics, True
        type_names: dict[int, str] = {}
        by_channel: dict[int, TopicStats] = {}
        count, start, end = 0, 2**63, 0
        for record in _complete_records(stream):
            if isinstance(record, Schema):
                type_names[record.id] = record.name
            elif isinstance(record, Channel):
                by_channel.setdefault(record.id, _topic_stats(record, type_names.get(record.schema_id, "")))
            elif isinstance(record, Message):
                by_channel[record.channel_id].message_count += 1
                count += 1
                start = min(start, record.log_time)
                end = max(end, record.log_time)
    file = FileStats(path.name, start if count else 0, end if count else 0, count)
    return file, list(by_channel.values()), False


def _scan_bag(paths: list[Path]) -> tuple[dict, list[bool]]:
    """The bag's metadata.yaml mapping built from its .mcap files, and which files are intact."""
    merged: dict[str, TopicStats] = {}
    files, intact = [], []
    for path in paths:
        file, topics, complete = _file_stats(path)
        files.append(file)
        intact.append(complete)
        for topic in topics:
            if topic.name in merged:
                merged[topic.name].message_count += topic.message_count
            else:
                merged[topic.name] = topic
    return bag_metadata(merged.values(), files), intact


def scan_metadata(bag: str | Path) -> tuple[dict, bool]:
    """The metadata.yaml mapping of a bag directory or .mcap file, built from its .mcap files alone.

    Also returns whether every file has its summary, that is, was closed cleanly.
    """
    metadata, intact = _scan_bag(mcap_files(bag))
    return metadata, all(intact)


def bag_info(bag_dir: str | Path) -> dict:
    """What `ros2 bag info` shows, as a dict, read from the .mcap files themselves.

    Keys: path, files, size_bytes, start_ns, end_ns, duration_ns, message_count, complete,
    cut_short, custom_data, and topics: {name: {type, message_count}}. complete: every file has its
    summary, so was closed cleanly, and the launcher did not record the recording as cut short;
    cut_short: the reason it did (`metadata.cut_short`), or None. `scan_metadata` gives the full
    metadata.yaml mapping, with QoS and type hashes, instead.
    """
    bag_dir = Path(bag_dir)
    paths = mcap_files(bag_dir)
    metadata, intact = _scan_bag(paths)
    start = metadata["starting_time"]["nanoseconds_since_epoch"]
    duration = metadata["duration"]["nanoseconds"]
    custom = read_custom_data(bag_dir) if bag_dir.is_dir() else {}
    cut = cut_short(custom)
    return {
        "path": str(bag_dir),
        "files": metadata["relative_file_paths"],
        "size_bytes": sum(path.stat().st_size for path in paths),
        "start_ns": start,
        "end_ns": start + duration,
        "duration_ns": duration,
        "message_count": metadata["message_count"],
        "complete": all(intact) and cut is None,
        "cut_short": cut,
        "custom_data": custom,
        "topics": {
            entry["topic_metadata"]["name"]: {
                "type": entry["topic_metadata"]["type"],
                "message_count": entry["message_count"],
            }
            for entry in metadata["topics_with_message_count"]
        },
    }


def _finish_file(path: Path, metadata: dict) -> None:
    """Rewrite a killed recorder's .mcap with its complete records and a summary.

    rosbags, unlike rosbag2, refuses an .mcap without its footer, so reindexing must end the file,
    not only rebuild metadata.yaml. The torn tail is unreadable anyway and is dropped.
    """
    tmp = path.with_name(path.name + ".reindex")
    out = McapFile(tmp)
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    with open(path, "rb") as stream:
        for record in _complete_records(stream):
            if isinstance(record, Schema) and record.id not in schema_ids:
                schema_ids[record.id] = out.writer.register_schema(record.name, record.encoding, record.data)
            elif isinstance(record, Channel) and record.id not in channel_ids:
                channel_ids[record.id] = out.writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0), record.metadata
                )
            elif isinstance(record, Message):
                out.writer.add_message(
                    channel_ids[record.channel_id], record.log_time, record.data, record.publish_time, record.sequence
                )
    out.close(metadata)
    tmp.replace(path)


def reindex(bag_dir: str | Path) -> Path:
    """Rebuild metadata.yaml of a bag directory from its .mcap files alone; returns its path.

    Files without a summary, a killed recorder's, are first rewritten up to their last complete
    record and finished, so every reader can open the bag. No process may still be writing it.
    """
    bag_dir = Path(bag_dir)
    paths = _directory_files(bag_dir)
    metadata, intact = _scan_bag(paths)
    for path, complete in zip(paths, intact):
        if not complete:
            _finish_file(path, metadata)
    metadata["custom_data"] = read_custom_data(bag_dir) or None
    return write_metadata_file(bag_dir, metadata)
