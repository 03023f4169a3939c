#!/usr/bin/env bash
# The main job on the default scenario: book Ch.3 tracking with the +1 A disturbance on axis 3,
# synchronous tracking control vs uncoupled PD, each run as a lockstep node graph and recorded;
# prints the comparison table from the two bags.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
out=${1:-$root/bags/demo}
rm -rf "$out/disturbed_sync" "$out/disturbed_pd" "$out/.disturbed_sync.run" "$out/.disturbed_pd.run"
mkdir -p "$out"
for law in sync pd; do
  python -m sync_tools.launch "$root/scenarios/ch3_disturbed_$law.yaml" --record "$out/disturbed_$law"
done
python -m sync_tools.report "$out/disturbed_sync" "$out/disturbed_pd"
