#!/usr/bin/env bash
# The whole test suite, from nothing: bootstrap (venv, wheels, rosidl build) then pytest in parallel.
# Extra arguments go to pytest (e.g. ./scripts/test.sh -k ring).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# Help before the bootstrap, so it costs nothing; every other argument is pytest's to judge.
for arg in "$@"; do
  case $arg in
    -h|--help)
      cat <<USAGE
usage: test.sh [-h] [PYTEST_ARG ...]

The whole test suite (test/: unit, node graph, reproduction of the book's results), run by
pytest on 2 workers after the bootstrap (venv, wheels, rosidl build on first use).
PYTEST_ARGs go to pytest as they are, e.g. test.sh -k ring, test.sh -x -q; pytest's own options:
source scripts/env.sh && python -m pytest --help.

  -h, --help  show this help and exit
USAGE
      exit 0 ;;
  esac
done
"$root/scripts/bootstrap.sh"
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
source "$root/scripts/env.sh"
cd "$root"
# loadfile keeps a module's shared graph runs on one worker; the modules go in conftest.py's order.
exec python -m pytest -n 2 --dist loadfile --no-loadscope-reorder -p no:cacheprovider -W ignore::DeprecationWarning --durations=12 "$@" test
