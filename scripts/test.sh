#!/usr/bin/env bash
# The test suite, from nothing: bootstrap (venv, wheels, rosidl build), the linter, then pytest in
# parallel. --fast runs the edit loop's tier (unit and in-process tests); extra arguments go to pytest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
fast=
args=()
# Help before the bootstrap, so it costs nothing; every other argument is pytest's to judge.
for arg in "$@"; do
  case $arg in
    -h|--help)
      cat <<USAGE
usage: test.sh [-h] [--fast] [PYTEST_ARG ...]

The whole test suite (test/: unit, node graph, bags, reproductions of the seeds' results) after
the bootstrap (venv, wheels, rosidl build on first use) and the linter (ruff check and ruff format
--check with src/ruff.toml), run by pytest on 2 workers. This is the README's test command and
what CI runs.
PYTEST_ARGs go to pytest as they are, e.g. test.sh -k ring, test.sh -x -q; pytest's own options:
source scripts/env.sh && python -m pytest --help.

  -h, --help  show this help and exit
  --fast      only the fast tier for the edit loop: the tests marked fast (the unit tests and the
              in-process modules; no node graph), about two minutes
USAGE
      exit 0 ;;
    --fast) fast=1 ;;
    *) args+=("$arg") ;;
  esac
done
"$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
cd "$root"
# The linter first: a finding is the change to make before a test is worth running.
ruff check --quiet src test || { echo "test.sh: ruff check found the above (ruff check --fix src test mends some)" >&2; exit 1; }
ruff format --check --quiet src test || { echo "test.sh: not formatted: ruff format src test" >&2; exit 1; }
if [ -n "$fast" ]; then
  exec python -m pytest -n 2 -m fast -p no:cacheprovider -W ignore::DeprecationWarning --durations=8 ${args[@]+"${args[@]}"} test
fi
# The multi-host test makes test hosts as network namespaces and drops packets with nft: as root,
# Debian's iproute2 and nftables are installed here when missing.
if ! command -v nft >/dev/null || ! command -v ip >/dev/null; then
  if [ "$(id -u)" = 0 ]; then
    echo "test.sh: installing nftables and iproute2 (apt-get) for the multi-host test" >&2
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nftables iproute2; } >/dev/null
  else
    echo "test.sh: warning: nft or ip missing and not root: test/graph/test_multi_host.py will fail" >&2
  fi
fi
# loadgroup with conftest.py's groups: a module's shared graph runs stay on one worker, the exclusive
# and heavy modules all go to one; the modules go in conftest.py's order.
exec python -m pytest -n 2 --dist loadgroup --no-loadscope-reorder -p no:cacheprovider -W ignore::DeprecationWarning \
  --durations=12 ${args[@]+"${args[@]}"} test
