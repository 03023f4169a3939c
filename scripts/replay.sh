#!/usr/bin/env bash
# Republish a bag with its recorded timing and QoS: replay.sh BAG [--rate R] [--topics T...] [--clock [HZ]] [--loop]
# [--start-offset S] [--wait-for-subscribers N] [--wait-timeout S].
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_tools.bag.replay "$@"
