# Source this file (`source scripts/env.sh`) for a shell with the workspace on its paths:
# the venv's Python, the ROS prefix the wheels laid out at the venv root, and our packages.
# It does not bootstrap; run ./scripts/bootstrap.sh first on a new machine.
#
# The venv is the underlay, the way /opt/ros/jazzy is for a ROS user: its entries go at the END of
# AMENT_PREFIX_PATH, CMAKE_PREFIX_PATH and LD_LIBRARY_PATH (moved there if already present), so a
# colcon overlay (`source install/setup.bash`, before or after this file) always wins, in every
# variable alike; Python already puts the venv's site-packages after PYTHONPATH's overlays.
# LD_LIBRARY_PATH is set here once, in that order, and the wheels' start-up hook (the .pth of
# ros-wheels-bootstrapper) is told it is done (_ROS_WHEELS_BOOTSTRAP_COMPLETE): left to itself, it
# re-executes every Python with LD_LIBRARY_PATH rebuilt from a set, in an order that changes from
# process to process (string hashing is randomized), so a library that is both in an overlay and in
# the venv (sync_msgs after `colcon build`) loaded from either at random.
# colcon chains the venv as an underlay (bootstrap writes .venv/local_setup.bash, which sources this
# file), so `source install/setup.bash` alone also gives all of this.
_sync_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

# _sync_path_edit VAR first|last DIR...: the path list VAR with each DIR exactly once, first or last
# (in the order given), the other entries kept in their order.
_sync_path_edit() {
  local var=$1 where=$2 part dir keep
  shift 2
  local -a parts=() kept=()
  IFS=: read -r -a parts <<<"${!var:-}"
  for part in "${parts[@]}"; do
    keep=1
    for dir in "$@"; do [ "$part" != "$dir" ] || keep=; done
    [ -z "$part" ] || [ -z "$keep" ] || kept+=("$part")
  done
  if [ "$where" = first ]; then kept=("$@" "${kept[@]}"); else kept=("${kept[@]}" "$@"); fi
  local IFS=:
  export "$var=${kept[*]}"
}

export VIRTUAL_ENV=$_sync_root/.venv
_sync_path_edit PATH first "$VIRTUAL_ENV/bin" "$_sync_root/scripts"
_sync_path_edit AMENT_PREFIX_PATH last "$VIRTUAL_ENV"
_sync_path_edit CMAKE_PREFIX_PATH last "$VIRTUAL_ENV"
# What the hook would add: the venv prefix's lib and the wheels' vendored ros_*.libs.
_sync_libs=("$VIRTUAL_ENV/lib")
for _sync_dir in "$VIRTUAL_ENV"/lib/python3.*/site-packages/ros_*.libs; do
  [ ! -d "$_sync_dir" ] || _sync_libs+=("$_sync_dir")
done
_sync_path_edit LD_LIBRARY_PATH last "${_sync_libs[@]}"
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
export SYNC_ROOT=$_sync_root
unset _sync_root _sync_libs _sync_dir
unset -f _sync_path_edit
