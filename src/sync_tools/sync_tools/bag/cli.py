"""`bag.sh info|reindex DIR`: what `ros2 bag info` prints, and metadata.yaml rebuilt after a crash.

    bag info DIR       the summary in the layout of Jazzy's `ros2 bag info`
    bag reindex DIR    finish .mcap files a killed recorder left open and rewrite metadata.yaml

`info` reads the .mcap files themselves, their summaries or record by record up to the last
complete one, so it also describes a bag whose recorder was killed, and says so on stderr. It also
says when the recording tool found the recording cut short, as custom_data sync_control.recording
records: the recorder killed, the run failed. A reindex keeps that record.
"""

import argparse
import sys
import time
from pathlib import Path

from .metadata import cut_short, read_custom_data
from .reader import reindex, scan_metadata

INDENT = " " * 19
_UNITS = ("B", "KiB", "MiB", "GiB", "TiB")


def format_size(size_bytes: int) -> str:
    """rosbag2's format_file_size: 1024-based units, no decimals for bytes, one otherwise."""
    size, index = float(size_bytes), 0
    while size >= 1024 and index < len(_UNITS) - 1:
        size /= 1024
        index += 1
    return f"{size:.{0 if index == 0 else 1}f} {_UNITS[index]}"


def _seconds(nanoseconds: int) -> str:
    # rosbag2 prints the milliseconds without zero padding (1.5 s and 1.005 s both read "1.5").
    milliseconds = nanoseconds // 1_000_000
    return f"{milliseconds // 1000}.{milliseconds % 1000}"


def format_time_point(nanoseconds: int) -> str:
    """rosbag2's format_time_point: local date and time, then seconds since the epoch."""
    milliseconds = nanoseconds // 1_000_000
    local = time.localtime(milliseconds // 1000)
    day = f"{local.tm_mday:2d}"
    return (
        time.strftime("%b ", local)
        + day
        + time.strftime(" %Y %H:%M:%S", local)
        + f".{milliseconds % 1000} ({_seconds(nanoseconds)})"
    )


def directory_size(bag: Path) -> int:
    """Bytes of every file of the bag directory (rosbag2 counts metadata.yaml too)."""
    if bag.is_file():
        return bag.stat().st_size
    return sum(path.stat().st_size for path in bag.iterdir() if path.is_file())


def format_info(bag: Path, metadata: dict) -> str:
    """The text `ros2 bag info` prints for this metadata (Jazzy layout, services included)."""
    start = metadata["starting_time"]["nanoseconds_since_epoch"]
    duration = metadata["duration"]["nanoseconds"]
    topics = metadata["topics_with_message_count"]
    lines = [""]
    files = metadata["relative_file_paths"]
    lines.append("Files:             " + (files[0] if files else ""))
    lines += [INDENT + path for path in files[1:]]
    lines += [
        f"Bag size:          {format_size(directory_size(bag))}",
        f"Storage id:        {metadata['storage_identifier']}",
        f"ROS Distro:        {metadata.get('ros_distro') or 'unknown'}",
        f"Duration:          {_seconds(duration)}s",
        f"Start:             {format_time_point(start)}",
        f"End:               {format_time_point(start + duration)}",
        f"Messages:          {metadata['message_count']}",
    ]
    rows = [
        f"Topic: {t['topic_metadata']['name']} | Type: {t['topic_metadata']['type']} | "
        f"Count: {t['message_count']} | Serialization Format: "
        f"{t['topic_metadata']['serialization_format']}"
        for t in topics
    ]
    lines.append("Topic information: " + (rows[0] if rows else ""))
    lines += [INDENT + row for row in rows[1:]]
    # We record no service events: Jazzy still prints the (empty) service section.
    lines += ["Service:           0", "Service information: "]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """`bag.sh`: the command line; the exit code."""
    parser = argparse.ArgumentParser(prog="bag.sh", description=__doc__.splitlines()[0])
    parser.add_argument(
        "command",
        choices=("info", "reindex"),
        help="info: the summary in the layout of ros2 bag info; reindex: finish the .mcap files a killed "
        "recorder left open and rewrite metadata.yaml",
    )
    parser.add_argument("bag", type=Path, help="bag directory (info also takes one .mcap file)")
    args = parser.parse_args(argv)
    try:
        if args.command == "info":
            metadata, complete = scan_metadata(args.bag)
            sys.stdout.write(format_info(args.bag, metadata))
            if not complete:
                print(
                    f"bag.sh: {args.bag} was not closed cleanly (read up to its last complete "
                    f"chunk); `bag.sh reindex {args.bag}` repairs it",
                    file=sys.stderr,
                )
            cut = cut_short(read_custom_data(args.bag)) if args.bag.is_dir() else None
            if cut:
                print(f"bag.sh: {args.bag} is incomplete: {cut}", file=sys.stderr)
            return 0
        if not args.bag.is_dir():
            raise FileNotFoundError(f"{args.bag}: no such bag directory")
        path = reindex(args.bag)
        metadata, _ = scan_metadata(args.bag)
        print(
            f"bag.sh: reindexed {args.bag}: {metadata['message_count']} messages in "
            f"{len(metadata['relative_file_paths'])} file(s), wrote {path}"
        )
        return 0
    except FileNotFoundError as error:
        print(f"bag.sh: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
