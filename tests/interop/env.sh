# Environment for the interop venv (source it: `. tests/interop/env.sh`), as a ROS 2 install's
# setup.bash would give: the venv's python and cmake first on PATH, the ament prefix (the ros-jazzy
# wheels and hodyn_msgs are installed into the venv prefix), the shared libraries of the wheels.
# Also the network rule of docs/testing.md for every rclpy process started from here: discovery on
# localhost only and a private domain id (kept if the caller already chose one).
_hodyn_interop_dir="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
export VIRTUAL_ENV="$_hodyn_interop_dir/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
_hodyn_site="$VIRTUAL_ENV/lib/python3.11/site-packages"
export PYTHONPATH="$_hodyn_site${PYTHONPATH:+:$PYTHONPATH}"
# What ros-wheels-bootstrapper would compute (it re-execs python to set it); setting it here and
# marking the bootstrap done saves that re-exec and makes the libraries visible to any child.
_hodyn_ld="$VIRTUAL_ENV/lib"
for _hodyn_libs in "$_hodyn_site"/ros_*.libs; do
    [ -d "$_hodyn_libs" ] && _hodyn_ld="$_hodyn_ld:$_hodyn_libs"
done
export LD_LIBRARY_PATH="$_hodyn_ld${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 100 + 1 ))}"
unset _hodyn_interop_dir _hodyn_site _hodyn_ld _hodyn_libs
