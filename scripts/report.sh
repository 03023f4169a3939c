#!/usr/bin/env bash
# Metrics table (and ratios, JSON, PNG plots) of recorded runs: report.sh BAG [BAG ...] [--json] [--no-plots] [--band B | --band-percent P]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_tools.report "$@"
