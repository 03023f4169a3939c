#!/usr/bin/env bash
# The nonlinear-dynamics toolkit: analyze.sh cases | run CASE | sweep CASE --param P --start A --stop B --step S --out DIR | plot DIR
# analyze.sh bench CASE is the toolkit's benchmark, which lives with the others (sync_bench).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
if [ "${1:-}" = bench ]; then
  shift
  exec python -m sync_bench.analysis "$@"
fi
exec python -m sync_tools.analysis.cli "$@"
