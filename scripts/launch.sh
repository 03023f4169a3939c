#!/usr/bin/env bash
# Run a scenario as a node graph: launch.sh SCENARIO [--record DIR] [--mode lockstep|realtime] [--set key=value]...
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_tools.launch "$@"
