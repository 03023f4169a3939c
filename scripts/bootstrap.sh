#!/usr/bin/env bash
# Set up everything from nothing, idempotently: .venv with pinned wheels, the rosidl build of
# src/sync_msgs installed into the venv prefix, and the Python packages installed editable.
# A second run only checks (a stamp of the inputs' hashes decides what must be redone).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=$root/.venv
py=$venv/bin/python
log() { printf 'bootstrap: %s\n' "$*" >&2; }
stamp_of() { cat "$@" | sha256sum | cut -c1-16; }

deps_stamp=$(stamp_of "$root/scripts/requirements.txt" "$root/scripts/constraints.txt")
if [ "$(cat "$venv/.deps-stamp" 2>/dev/null)" != "$deps_stamp" ]; then
  t0=$SECONDS
  log "creating $venv and installing pinned wheels (about a minute)"
  [ -x "$py" ] || python3.11 -m venv "$venv"
  "$py" -m pip install -q --disable-pip-version-check 2> >(grep -v "^WARNING: Location" >&2) \
    -r "$root/scripts/requirements.txt" -c "$root/scripts/constraints.txt"
  # The wheels' exported CMake targets name the wheel build machine's include paths.
  pyinc=$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  npinc=$("$py" -c 'import numpy; print(numpy.get_include())')
  { grep -rl /opt/python/cp311-cp311 "$venv/share" --include='*.cmake' || true; } | xargs -r sed -i \
    -e "s#/opt/python/cp311-cp311/include/python3.11#$pyinc#g" \
    -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$npinc#g"
  echo "$deps_stamp" > "$venv/.deps-stamp"
  rm -f "$venv/.msgs-stamp"
  log "wheels installed in $((SECONDS - t0)) s"
fi

msgs_stamp=$(stamp_of "$venv/.deps-stamp" $(find "$root/src/sync_msgs" -type f | sort))
if [ "$(cat "$venv/.msgs-stamp" 2>/dev/null)" != "$msgs_stamp" ]; then
  t0=$SECONDS
  log "building src/sync_msgs (rosidl) into the venv"
  build=$root/build/sync_msgs-venv
  rm -rf "$build"; mkdir -p "$build"
  PATH=$venv/bin:$PATH cmake -S "$root/src/sync_msgs" -B "$build" -DCMAKE_PREFIX_PATH="$venv" \
    -DCMAKE_INSTALL_PREFIX="$venv" -DPython3_EXECUTABLE="$py" -DBUILD_TESTING=OFF >"$build.log" 2>&1 \
    && PATH=$venv/bin:$PATH cmake --build "$build" -j"$(nproc)" >>"$build.log" 2>&1 \
    && cmake --install "$build" >>"$build.log" 2>&1 \
    || { log "sync_msgs build failed; see $build.log"; tail -n 30 "$build.log" >&2; exit 1; }
  echo "$msgs_stamp" > "$venv/.msgs-stamp"
  log "sync_msgs built in $((SECONDS - t0)) s"
fi

pkgs_stamp=$(stamp_of "$venv/.msgs-stamp" "$root"/src/sync_*/setup.py)
if [ "$(cat "$venv/.pkgs-stamp" 2>/dev/null)" != "$pkgs_stamp" ]; then
  log "installing sync_control, sync_sim, sync_tools (editable)"
  for p in sync_control sync_sim sync_tools; do
    "$py" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e "$root/src/$p"
  done
  echo "$pkgs_stamp" > "$venv/.pkgs-stamp"
fi
"$py" - <<'PY' || { log "environment check failed"; exit 1; }
import os, sys
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
import rclpy, pinocchio, mcap, numpy            # noqa: F401
from sync_msgs.msg import SyncError             # noqa: F401
import sync_control.core, sync_sim.plants, sync_tools  # noqa: F401
PY
[ -n "${BOOTSTRAP_QUIET:-}" ] || log "ok"
