#!/usr/bin/env bash
# Set-up shared by every make target, idempotent: checks the tools, creates or reuses .venv with
# the pinned wheels of requirements.txt, rewrites the wheel builder's paths in .venv/share, and
# colcon-builds src/ into ros2_ws/install when anything in src/ or config/ changed.
# Usage: scripts/bootstrap.sh            (then run commands through scripts/with-env.sh)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=$ROOT/.venv
WS=$ROOT/ros2_ws
PY=${PYTHON:-python3.11}
started=$(date +%s)
mkdir -p "$WS"
# Two set-ups at once (two make targets, a test and a helper) must not build over each other.
exec 9>"$WS/.vsd-setup.lock"
flock 9

die() { echo "vsd setup: $*" >&2; exit 1; }

# 1. Tools the wheels and colcon need; one line each that says what to install.
command -v "$PY" >/dev/null 2>&1 \
  || die "Python 3.11 not found: install python3.11 with its venv and dev packages (apt-get install python3.11 python3.11-venv python3.11-dev), or set PYTHON=/path/to/python3.11"
"$PY" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' \
  || die "$PY is $("$PY" -c 'import sys; print(sys.version.split()[0])'), but the ROS 2 Jazzy wheels need Python 3.11: install python3.11 or set PYTHON=/path/to/python3.11"
"$PY" -c 'import os, sys, sysconfig; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
  || die "Python 3.11 headers (Python.h) missing: install python3.11-dev"
command -v cc >/dev/null 2>&1 || die "no C compiler (cc): install gcc (apt-get install build-essential)"
command -v c++ >/dev/null 2>&1 || die "no C++ compiler (c++): install g++ (apt-get install build-essential)"
command -v cmake >/dev/null 2>&1 || die "cmake not found: install cmake (apt-get install cmake)"
command -v make >/dev/null 2>&1 || die "make not found: install make (apt-get install build-essential)"

# 2. The virtual environment with pinned wheels; reinstalled only when requirements.txt changes.
if [ ! -x "$VENV/bin/python" ]; then
  echo "vsd setup: creating .venv with $PY"
  "$PY" -m venv "$VENV" || die "could not create .venv: install python3.11-venv"
fi
want=$(sha256sum "$ROOT/requirements.txt" | cut -d' ' -f1)
if [ "$(cat "$VENV/.vsd-requirements" 2>/dev/null)" != "$want" ]; then
  echo "vsd setup: installing the pinned wheels of requirements.txt into .venv (log: .venv/pip-install.log)"
  if ! "$VENV/bin/python" -m pip install --disable-pip-version-check -r "$ROOT/requirements.txt" \
       >"$VENV/pip-install.log" 2>&1; then
    pkg=$(grep -oE "(No matching distribution found for|satisfies the requirement) [^ ]+" "$VENV/pip-install.log" \
          | head -n1 | awk '{print $NF}')
    [ -n "$pkg" ] || pkg=$(grep -oE "Downloading [^ ]+|Collecting [^ ]+" "$VENV/pip-install.log" | tail -n1 | awk '{print $2}')
    tail -n 5 "$VENV/pip-install.log" >&2
    die "failed to download or install ${pkg:-a package} (full log: .venv/pip-install.log)"
  fi
  # The ROS wheels' CMake files name the wheel builder's interpreter; point them at ours.
  py_inc=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  np_inc=$("$VENV/bin/python" -c 'import numpy; print(numpy.get_include())')
  # (|| true: on a re-install, after a change of requirements.txt, nothing is left to rewrite)
  { grep -rlF /opt/python/cp311-cp311 "$VENV/share" || true; } | while read -r f; do
    sed -i -e "s#/opt/python/cp311-cp311/include/python3.11#$py_inc#g" \
           -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$np_inc#g" \
           -e "s#/opt/python/cp311-cp311#$VENV#g" "$f"
  done
  echo "$want" >"$VENV/.vsd-requirements"
fi

# 3. colcon build of our packages, only when a source or config file is newer than the last build.
# Standard packages the wheels lack are built from fallback/ (hidden from any other colcon build
# by fallback/COLCON_IGNORE), each only when the environment has no package of that name.
base_paths=(../src)
for pkg in tf2_msgs; do
  [ -f "$VENV/share/ament_index/resource_index/packages/$pkg" ] || base_paths+=("../fallback/$pkg")
done
stamp=$WS/.vsd-build-stamp
if [ ! -f "$stamp" ] || [ "$VENV/.vsd-requirements" -nt "$stamp" ] \
   || [ -n "$(find "$ROOT/src" "$ROOT/config" "$ROOT/fallback" -newer "$stamp" -print -quit)" ]; then
  echo "vsd setup: colcon build (log: ros2_ws/colcon-build.log)"
  (
    cd "$WS"
    # shellcheck disable=SC1091
    VSD_NO_WORKSPACE=1 . "$VENV/bin/activate"      # the venv alone: not the install being rebuilt
    export AMENT_PREFIX_PATH=$VIRTUAL_ENV CMAKE_PREFIX_PATH=$VIRTUAL_ENV
    colcon build --base-paths "${base_paths[@]}" --event-handlers console_direct- \
      --cmake-args -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python" -DBUILD_TESTING=OFF \
      >"$WS/colcon-build.log" 2>&1
  ) || { tail -n 30 "$WS/colcon-build.log" >&2; die "colcon build failed (full log: ros2_ws/colcon-build.log)"; }
  touch "$stamp"
fi

# 4. `vsd-run PKG EXE`: the `ros2 run` equivalent here (there is no ros2 CLI in the wheels).
cat >"$VENV/bin/vsd-run" <<RUN
#!/usr/bin/env bash
# Equivalent of 'ros2 run PKG EXE [ARGS...]' for this workspace (generated by scripts/bootstrap.sh).
exec "$ROOT/scripts/with-env.sh" vsd-run-inner "\$@"
RUN
chmod +x "$VENV/bin/vsd-run"
# 5. `. .venv/bin/activate` alone gives the whole workspace (vsd_msgs, the vsd packages), as
# `source install/setup.bash` does on a stock install.
grep -qF 'VSD_NO_WORKSPACE' "$VENV/bin/activate" || cat >>"$VENV/bin/activate" <<ACTIVATE

# The vsd workspace (appended by scripts/bootstrap.sh): the ROS wheels' libraries, ros2_ws/install.
if [ -z "\${VSD_NO_WORKSPACE:-}" ]; then VSD_ROOT="$ROOT"; . "$ROOT/scripts/workspace-env.sh"; fi
ACTIVATE
echo "vsd setup: ready in $(( $(date +%s) - started )) s"
