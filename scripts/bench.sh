#!/usr/bin/env bash
# Lockstep speed of the floor (a minimal rclpy ring), the graph in each layout and the in-process
# reference for rings of 3 to 50 axes; realtime deadlines at 200 Hz; plant, law and check costs. One run.
# Every run takes a free ROS domain itself (the launcher's --domain auto), so ROS_DOMAIN_ID is not used.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_bench.bench "$@"
