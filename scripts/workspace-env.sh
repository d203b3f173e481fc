# The workspace environment on top of an activated .venv: the ROS wheels' libraries and the
# colcon install of ros2_ws (what `source install/setup.bash` gives on a stock install).
# Sourced, with VSD_ROOT set to the repository, by scripts/with-env.sh and by .venv/bin/activate
# (scripts/bootstrap.sh appends it), so `. .venv/bin/activate` alone makes vsd_msgs and the vsd
# packages importable. POSIX sh: it runs in the user's interactive shell (no set -e here).
: "${VSD_ROOT:?set VSD_ROOT to the repository before sourcing workspace-env.sh}"
export AMENT_PREFIX_PATH=$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}
export CMAKE_PREFIX_PATH=$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}
# The ROS wheels re-exec every Python process to set LD_LIBRARY_PATH; setting it here once
# saves that second start-up in every node and test subprocess.
vsd_ros_libs=$(find "$VIRTUAL_ENV/lib/python3.11/site-packages" -maxdepth 1 -type d -name 'ros_*.libs' | tr '\n' ':')
export LD_LIBRARY_PATH=$VIRTUAL_ENV/lib:$vsd_ros_libs${LD_LIBRARY_PATH:-}
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
if [ -f "$VSD_ROOT/ros2_ws/install/local_setup.sh" ]; then
  # shellcheck disable=SC1091
  COLCON_CURRENT_PREFIX="$VSD_ROOT/ros2_ws/install" . "$VSD_ROOT/ros2_ws/install/local_setup.sh"
fi
unset vsd_ros_libs
