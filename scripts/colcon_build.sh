#!/usr/bin/env bash
# `colcon build` of src/ from nothing: bootstrap (venv with colcon, wheels), env.sh, then colcon from
# the repo root, so it writes build/, install/ and log/ there and reads colcon.meta.
# Extra arguments go to `colcon build` (e.g. --packages-select sync_msgs, --install-base DIR).
# Then: `source install/setup.bash` (alone, or after scripts/env.sh) and run the installed executables.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BOOTSTRAP_QUIET=1 "$root/scripts/bootstrap.sh"
source "$root/scripts/env.sh"
cd "$root"
exec colcon build "$@"
