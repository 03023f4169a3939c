# Source this file (`source scripts/env.sh`) for a shell with the workspace on its paths:
# the venv's Python, the ROS prefix the wheels laid out at the venv root, and our packages.
# It does not bootstrap; run ./scripts/bootstrap.sh first on a new machine.
_sync_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export VIRTUAL_ENV=$_sync_root/.venv
export PATH=$VIRTUAL_ENV/bin:$_sync_root/scripts:$PATH
export AMENT_PREFIX_PATH=$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}
export CMAKE_PREFIX_PATH=$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}
export SYNC_ROOT=$_sync_root
unset _sync_root
