#!/usr/bin/env bash
# The nonlinear-dynamics toolkit: analyze.sh cases | run CASE | sweep CASE --param P --start A --stop B --step S --out DIR | plot DIR
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
exec python -m sync_tools.analysis.cli "$@"
