#!/usr/bin/env bash
# The main job on the default scenario: book Ch.3 tracking with the +1 A disturbance on axis 3,
# synchronous tracking control vs uncoupled PD, each run as a lockstep node graph and recorded;
# prints the comparison table from the two bags.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
usage() {
  cat <<USAGE
usage: demo.sh [-h] [OUT]

Book Ch.3 tracking with a +1 A disturbance on axis 3: synchronous tracking control (3.26) vs
uncoupled PD, each run as a lockstep node graph recorded to OUT/disturbed_sync and
OUT/disturbed_pd (replaced if there), then the report comparing the two bags.

  OUT         where the bags go (default: $root/bags/demo)
  -h, --help  show this help and exit
USAGE
}
# Arguments are checked before the bootstrap, so --help and mistakes cost nothing.
out=$root/bags/demo
case $# in
  0) ;;
  1) case $1 in
       -h|--help) usage; exit 0 ;;
       -*) echo "demo.sh: error: unknown option $1 (see demo.sh --help)" >&2; exit 2 ;;
       *) out=$1 ;;
     esac ;;
  *) echo "demo.sh: error: takes at most one argument (OUT), got $# (see demo.sh --help)" >&2; exit 2 ;;
esac
"$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
rm -rf "$out/disturbed_sync" "$out/disturbed_pd" "$out/.disturbed_sync.run" "$out/.disturbed_pd.run"
mkdir -p "$out"
for law in sync pd; do
  python -m sync_tools.launch "$root/scenarios/ch3_disturbed_$law.yaml" --record "$out/disturbed_$law"
done
python -m sync_tools.report "$out/disturbed_sync" "$out/disturbed_pd"
