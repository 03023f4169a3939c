"""Test helper run as a child process: publish SyncError messages once a subscriber has matched.

    python sync_error_publisher.py TOPIC COUNT [RATE_HZ]

Messages carry step = 0..COUNT-1 and agent = 7. Exits 0 once every message is acknowledged, 1 if
no subscriber matched or the acknowledgements did not come within the timeouts.
"""

import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sync_msgs.msg import SyncError

MATCH_TIMEOUT_S = 15.0
ACK_TIMEOUT_S = 15.0


def main() -> int:
    topic, count = sys.argv[1], int(sys.argv[2])
    period = 1.0 / float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    rclpy.init()
    node = rclpy.create_node("sync_error_publisher")
    # Keep-all so that a burst faster than the subscriber cannot overwrite unacknowledged samples.
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    publisher = node.create_publisher(SyncError, topic, qos)
    deadline = time.monotonic() + MATCH_TIMEOUT_S
    while publisher.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            return 1
        time.sleep(0.01)
    start = time.monotonic()
    for step in range(count):
        publisher.publish(SyncError(agent=7, step=step, e=[float(step)], w=[0.5 * step]))
        if period:
            time.sleep(max(0.0, start + (step + 1) * period - time.monotonic()))
    elapsed = time.monotonic() - start
    acked = publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
    print(f"published {count} in {elapsed:.3f} s, acked={acked}", flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0 if acked else 1


if __name__ == "__main__":
    sys.exit(main())
