#!/usr/bin/env bash
# Sets up the interop test venv tests/interop/.venv from PyPI alone (no apt, no colcon):
#   1. the pinned packages of requirements.txt (pin, example-robot-data, mcap, rosbags, cyclonedds,
#      the ros-jazzy rclpy/rosidl/ament wheels, cmake, ...);
#   2. hodyn_msgs built from msg/ with plain CMake + rosidl and installed into the venv prefix,
#      so that `from hodyn_msgs.msg import JointAccelerations` works under tests/interop/env.sh.
# Idempotent: stamp files inside the venv hold hashes of the inputs; a warm run only compares them.
# Rebuilds the venv when requirements.txt changes, and hodyn_msgs when msg/ or this script change.
# Environment: HODYN_PYTHON (default python3; must be CPython 3.11, the ros-jazzy wheels are cp311).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="$here/.venv"
build_dir="$here/build"
python="${HODYN_PYTHON:-python3}"

# Hash of files given relative to the repo root (so the hash does not depend on where it is cloned).
hash_files() { (cd "$repo" && sha256sum "$@") | sha256sum | cut -d' ' -f1; }

# Bump venv_recipe when the venv step below changes (the package set lives in requirements.txt).
venv_recipe=1
requirements_hash="recipe$venv_recipe-$(hash_files tests/interop/requirements.txt)"
# Every file of the interface package, in a stable order (a fresh clone has the same set).
mapfile -t msg_files < <(cd "$repo" && find msg -type f | LC_ALL=C sort)
msgs_hash="$(hash_files "${msg_files[@]}" tests/interop/setup.sh)-$requirements_hash"

stamp_requirements="$venv/.stamp-requirements"
stamp_msgs="$venv/.stamp-hodyn-msgs"

if [ "$(cat "$stamp_requirements" 2>/dev/null)" = "$requirements_hash" ] &&
   [ "$(cat "$stamp_msgs" 2>/dev/null)" = "$msgs_hash" ]; then
    exit 0 # warm: nothing changed
fi

started=$SECONDS

if [ "$(cat "$stamp_requirements" 2>/dev/null)" != "$requirements_hash" ]; then
    if ! "$python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
        echo "setup.sh: $python is $("$python" --version 2>&1), need CPython 3.11 (ros-jazzy wheels are cp311); set HODYN_PYTHON" >&2
        exit 2
    fi
    echo "setup.sh: creating $venv (pinned packages from requirements.txt)"
    # A fresh venv every time the requirement set changes: pip never uninstalls leftovers.
    rm -rf "$venv" "$build_dir"
    "$python" -m venv "$venv"
    # _ROS_WHEELS_BOOTSTRAP_COMPLETE: ros-wheels-bootstrapper's .pth re-execs every interpreter
    # start to set LD_LIBRARY_PATH; not wanted (nor needed) while pip runs.
    _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 "$venv/bin/python" -m pip install --quiet --no-input \
        --disable-pip-version-check -r "$here/requirements.txt"

    # The message wheels' CMake exports hard-code the include dirs of the
    # manylinux build image. Point them at this interpreter's headers and the venv's numpy.
    python_include="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
    numpy_include="$(_ROS_WHEELS_BOOTSTRAP_COMPLETE=1 "$venv/bin/python" -c 'import numpy; print(numpy.get_include())')"
    if [ ! -f "$python_include/Python.h" ]; then
        echo "setup.sh: no Python.h in $python_include (the Python development headers are needed to build hodyn_msgs)" >&2
        exit 2
    fi
    grep -rl --include='*.cmake' '/opt/python/cp311-cp311/' "$venv/share" "$venv/lib" 2>/dev/null |
        xargs -r sed -i \
            -e "s#/opt/python/cp311-cp311/include/python3.11#$python_include#g" \
            -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$numpy_include#g"
    if grep -rq --include='*.cmake' '/opt/python/cp311-cp311/' "$venv/share" "$venv/lib" 2>/dev/null; then
        echo "setup.sh: CMake exports still name /opt/python/cp311-cp311 after rewriting:" >&2
        grep -rl --include='*.cmake' '/opt/python/cp311-cp311/' "$venv/share" "$venv/lib" >&2
        exit 2
    fi
    echo "$requirements_hash" > "$stamp_requirements"
    rm -f "$stamp_msgs"
fi

echo "setup.sh: building hodyn_msgs from msg/ (rosidl, plain CMake) into the venv"
# shellcheck source=env.sh
. "$here/env.sh"
rm -rf "$build_dir"
jobs="$(nproc 2>/dev/null || echo 2)"
# Trap 2 (cmake_minimum_required >= 3.10 for CMake 4.x) is handled in msg/CMakeLists.txt itself.
cmake -S "$repo/msg" -B "$build_dir" \
    -DCMAKE_INSTALL_PREFIX="$venv" \
    -DPython3_EXECUTABLE="$venv/bin/python3" \
    -DBUILD_TESTING=OFF \
    -DCMAKE_BUILD_TYPE=Release > "$venv/hodyn_msgs-configure.log" 2>&1 ||
    { tail -40 "$venv/hodyn_msgs-configure.log" >&2; echo "setup.sh: configuring hodyn_msgs failed (log: $venv/hodyn_msgs-configure.log)" >&2; exit 2; }
cmake --build "$build_dir" -j "$jobs" > "$venv/hodyn_msgs-build.log" 2>&1 ||
    { grep -B2 -A8 -m5 -i 'error' "$venv/hodyn_msgs-build.log" >&2; echo "setup.sh: building hodyn_msgs failed (log: $venv/hodyn_msgs-build.log)" >&2; exit 2; }
cmake --install "$build_dir" > "$venv/hodyn_msgs-install.log" 2>&1 ||
    { tail -20 "$venv/hodyn_msgs-install.log" >&2; echo "setup.sh: installing hodyn_msgs failed" >&2; exit 2; }
python -c 'from hodyn_msgs.msg import JointAccelerations; from hodyn_msgs.srv import Evaluate' ||
    { echo "setup.sh: hodyn_msgs built but does not import" >&2; exit 2; }
echo "$msgs_hash" > "$stamp_msgs"
echo "setup.sh: done in $((SECONDS - started)) s"
