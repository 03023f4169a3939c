"""The rosbag2 bag description (`metadata.yaml`, version 9) and its QoS encoding.

The writer produces it when a bag is closed; `reindex` rebuilds it from the .mcap files of a bag
whose recorder was killed. The layout follows Jazzy's rosbag2, so `ros2 bag` and rosbags read our
bags.
"""

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import yaml

METADATA_FILE = "metadata.yaml"
# custom_data entries a recording tool writes: "complete", or why the recording was cut short
# (the recorder killed mid-run), and how many messages of other publishers it left out.
RECORDING_KEY = "sync_control.recording"
FOREIGN_KEY = "sync_control.foreign_messages"
VERSION = 9
ROS_DISTRO = "jazzy"


@dataclass
class TopicStats:
    """One topic of a bag as metadata.yaml lists it."""

    name: str
    type: str
    offered_qos_profiles: list[dict]
    type_hash: str
    message_count: int = 0


@dataclass
class FileStats:
    """One .mcap file of a bag: its name relative to the bag directory and its message span."""

    path: str
    start_ns: int
    end_ns: int
    message_count: int


class _NoAliasDumper(yaml.SafeDumper):
    """No anchors (&id001) for objects that occur twice: rosbag2 never writes them."""

    def ignore_aliases(self, data):
        return True


def dump_yaml(data) -> str:
    """YAML text in rosbag2's style: block style, keys in insertion order, no anchors."""
    return yaml.dump(data, Dumper=_NoAliasDumper, sort_keys=False, default_flow_style=False)


def _duration(nanoseconds: int) -> dict:
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}


def qos_dict(profile) -> dict:
    """An rclpy QoSProfile as a v9 offered-QoS entry: lowercase policy names, sec/nsec durations.

    A dict is taken to be such an entry already and returned as a copy.
    """
    if isinstance(profile, dict):
        return dict(profile)
    return {
        "history": profile.history.name.lower(),
        "depth": profile.depth,
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": _duration(profile.deadline.nanoseconds),
        "lifespan": _duration(profile.lifespan.nanoseconds),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration.nanoseconds),
        "avoid_ros_namespace_conventions": profile.avoid_ros_namespace_conventions,
    }


def qos_yaml(profiles: Iterable) -> str:
    """The offered QoS profiles as the YAML string an MCAP channel carries."""
    return dump_yaml([qos_dict(p) for p in profiles])


def parse_qos_yaml(text: str) -> list[dict]:
    """The inverse of `qos_yaml`; an empty string gives an empty list."""
    return yaml.safe_load(text) or []


def bag_metadata(topics: Iterable[TopicStats], files: Iterable[FileStats]) -> dict:
    """The `rosbag2_bagfile_information` mapping of metadata.yaml for these topics and files."""
    files = list(files)
    spans = [f for f in files if f.message_count]
    start = min((f.start_ns for f in spans), default=0)
    end = max((f.end_ns for f in spans), default=0)
    return {
        "version": VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.message_count for f in files),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": [qos_dict(p) for p in t.offered_qos_profiles],
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.message_count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                "duration": {"nanoseconds": f.end_ns - f.start_ns},
                "message_count": f.message_count,
            }
            for f in files
        ],
        "custom_data": None,
        "ros_distro": ROS_DISTRO,
    }


def write_metadata_file(directory: Path, metadata: dict) -> Path:
    """Write metadata.yaml into the bag directory, replacing any old one atomically."""
    path = Path(directory) / METADATA_FILE
    tmp = path.with_name(METADATA_FILE + ".tmp")
    tmp.write_text(dump_yaml({"rosbag2_bagfile_information": metadata}))
    tmp.replace(path)
    return path


def read_metadata_file(directory: Path) -> dict:
    """The `rosbag2_bagfile_information` mapping of a bag directory's metadata.yaml."""
    text = (Path(directory) / METADATA_FILE).read_text()
    return yaml.safe_load(text)["rosbag2_bagfile_information"]


def update_custom_data(directory: Path, data: dict) -> None:
    """Merge string entries into the bag's `custom_data`, rosbag2's free map of strings.

    `reindex` keeps them, so how a recording ended stays with the bag.
    """
    metadata = read_metadata_file(directory)
    custom = dict(metadata.get("custom_data") or {})
    custom.update({str(k): str(v) for k, v in data.items()})
    metadata["custom_data"] = custom
    write_metadata_file(directory, metadata)


def read_custom_data(directory: Path) -> dict:
    """The bag's `custom_data`, empty if it has none or no readable metadata.yaml."""
    try:
        return dict(read_metadata_file(directory).get("custom_data") or {})
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return {}


def cut_short(custom: dict) -> str | None:
    """Why the recording was cut short, from the bag's custom_data; None if it was not or no tool said."""
    value = custom.get(RECORDING_KEY, "complete")
    return None if value == "complete" else value
