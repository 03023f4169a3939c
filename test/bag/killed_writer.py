"""Test helper run as a child process: write SyncError messages into a bag until killed.

    python killed_writer.py BAG_DIR CHUNK_SIZE_BYTES REPORT_AFTER

Messages carry step = 0, 1, 2, ... and log time = step + 1 ns. After REPORT_AFTER messages it
prints "wrote REPORT_AFTER of SIZE bytes" and goes on writing, so that the kill lands mid-work.
"""

import sys
from pathlib import Path

from rclpy.serialization import serialize_message
from sync_msgs.msg import SyncError

from sync_tools.bag.writer import BagWriter


def main() -> None:
    directory, chunk_size, report_after = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
    bag = BagWriter(directory, chunk_size_bytes=chunk_size)
    bag.add_topic("/sync", "sync_msgs/msg/SyncError")
    step = 0
    while True:
        # All float64[] non-empty, so the payloads are exact CDR that rosbags accepts.
        data = serialize_message(SyncError(agent=1, step=step, e=[0.25], w=[0.5], w_dot=[0.0], eps=[0.0], z=[0.0]))
        bag.write("/sync", data, step + 1, step + 1)
        step += 1
        if step == report_after:
            print(f"wrote {step} of {len(data)} bytes", flush=True)


if __name__ == "__main__":
    main()
