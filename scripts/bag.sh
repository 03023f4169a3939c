#!/usr/bin/env bash
# Inspect or repair a bag: bag.sh info DIR (what ros2 bag info prints) | bag.sh reindex DIR (after a killed recorder).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_tools.bag.cli "$@"
