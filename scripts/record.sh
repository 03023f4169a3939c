#!/usr/bin/env bash
# Record the live ROS graph of the current ROS_DOMAIN_ID to a rosbag2 MCAP bag: record.sh -o DIR [TOPIC...] [--compression zstd|lz4|none] [--max-bag-size BYTES] [--max-bag-duration S]
# (all topics by default; SIGINT/SIGTERM close the bag).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_tools.bag.recorder "$@"
