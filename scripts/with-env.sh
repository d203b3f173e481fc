#!/usr/bin/env bash
# Run a command in the workspace environment: .venv, the ROS wheels' libraries and the
# colcon install of ros2_ws (what `source install/setup.bash` gives on a stock install).
# Usage: scripts/with-env.sh CMD [ARGS...]
#        scripts/with-env.sh vsd-run-inner PKG EXE [ARGS...]   (what `vsd-run` / `ros2 run` do)
set -eo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[ -x "$ROOT/.venv/bin/python" ] || { echo "vsd: .venv missing: run 'make test' or scripts/bootstrap.sh first" >&2; exit 1; }
# shellcheck disable=SC1091
VSD_NO_WORKSPACE=1 . "$ROOT/.venv/bin/activate"   # the venv alone: this checkout's workspace below
VSD_ROOT=$ROOT
# shellcheck disable=SC1091
. "$ROOT/scripts/workspace-env.sh"
if [ "${1:-}" = vsd-run-inner ]; then
  shift
  [ $# -ge 2 ] || { echo "usage: vsd-run PACKAGE EXECUTABLE [ARGS...]   (same as 'ros2 run')" >&2; exit 2; }
  pkg=$1 exe=$2; shift 2
  IFS=: read -ra prefixes <<<"$AMENT_PREFIX_PATH"
  for p in "${prefixes[@]}"; do
    [ -x "$p/lib/$pkg/$exe" ] && exec "$p/lib/$pkg/$exe" "$@"
  done
  echo "vsd-run: no executable '$exe' in package '$pkg' (searched lib/$pkg in AMENT_PREFIX_PATH)" >&2
  exit 1
fi
exec "$@"
