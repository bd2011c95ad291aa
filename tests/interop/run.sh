#!/usr/bin/env bash
# The interop test suite: independent Python tools (Pinocchio, rclpy + hodyn_msgs, mcap, rosbags,
# cyclonedds) against the hodyn binary. Called by tests/run.sh; runs on a fresh clone by itself:
#   1. tests/interop/setup.sh   the pinned venv + hodyn_msgs (fast when nothing changed)
#   2. cargo build --release --locked   (honours CARGO_TARGET_DIR, else target/)
#   3. pytest -q tests/interop, with HODYN_BIN pointing at the binary.
# Network rule (docs/testing.md): pytest and every process it starts get
# ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private ROS_DOMAIN_ID (1..100, from the PID, unless
# set). When we may (root, `unshare` and `ip` present, namespaces allowed), pytest runs inside a
# private network namespace with only loopback up, where nothing can leave the machine at all.
# HODYN_INTEROP_NETNS=0 turns the namespace off (e.g. to debug), =1 makes its absence an error.
# Extra arguments go to pytest (e.g. `tests/interop/run.sh -k pinocchio`).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
cd "$repo"

"$here/setup.sh"

# The binary with the Zenoh backend, for test_zenoh.py (docs/zenoh.md); HODYN_ZENOH=0: without
# it (test_zenoh.py is then reported as skipped).
export HODYN_ZENOH="${HODYN_ZENOH:-1}"
features=()
[ "$HODYN_ZENOH" = 1 ] && features=(--features zenoh)
echo "interop: cargo build --release --locked ${features[*]}"
cargo build --release --locked --quiet "${features[@]}"
target_dir="${CARGO_TARGET_DIR:-$repo/target}"
case "$target_dir" in /*) ;; *) target_dir="$repo/$target_dir" ;; esac
built_bin="$target_dir/release/hodyn"
if [ ! -x "$built_bin" ]; then
    echo "interop: no binary at $built_bin after cargo build" >&2
    exit 2
fi
# A private copy, taken right after the build: with a target dir shared between worktrees
# (CARGO_TARGET_DIR), another checkout's build may replace release/hodyn while the tests run.
export HODYN_BIN="$here/.venv/hodyn-under-test"
cp "$built_bin" "$HODYN_BIN.tmp" && mv -f "$HODYN_BIN.tmp" "$HODYN_BIN"

export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 100 + 1 ))}"
# shellcheck source=env.sh
. "$here/env.sh"

pytest_cmd=(python -m pytest -q -p no:cacheprovider "$here" "$@")

netns="${HODYN_INTEROP_NETNS:-auto}"
netns_usable() {
    [ "$(id -u)" = 0 ] && command -v unshare > /dev/null && command -v ip > /dev/null &&
        unshare -n sh -c 'ip link set lo up' 2> /dev/null
}
if [ "$netns" != 0 ] && netns_usable; then
    echo "interop: pytest in a private network namespace (loopback only), ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
    export HODYN_INTEROP_IN_NETNS=1
    exec unshare -n sh -c 'ip link set lo up && exec "$@"' sh "${pytest_cmd[@]}"
elif [ "$netns" = 1 ]; then
    echo "interop: HODYN_INTEROP_NETNS=1 but no private network namespace (needs root, unshare from util-linux, ip from iproute2)" >&2
    exit 2
else
    echo "interop: pytest without a network namespace (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, ROS_DOMAIN_ID=$ROS_DOMAIN_ID)"
    exec "${pytest_cmd[@]}"
fi
