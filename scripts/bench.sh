#!/usr/bin/env bash
# Lockstep speed of the graph (3 and 6 axes, 4 arms) and the in-process reference, and the plant cost, in one run.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-77}
exec python -m sync_tools.bench "$@"
