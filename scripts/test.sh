#!/usr/bin/env bash
# The whole test suite, from nothing: bootstrap (venv, wheels, rosidl build) then pytest in parallel.
# Extra arguments go to pytest (e.g. ./scripts/test.sh -k ring).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
cd "$root"
# loadfile keeps a module's shared graph runs on one worker.
exec python -m pytest -n 2 --dist loadfile -p no:cacheprovider -W ignore::DeprecationWarning "$@" test
