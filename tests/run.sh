#!/usr/bin/env bash
# The whole test suite: what README calls "the test command" and what .ci/run executes.
# Sets up everything it needs itself (Rust via cargo, Python interop venv when present).
set -euo pipefail
cd "$(dirname "$0")/.."

# The interop suite's venv (pinned PyPI packages and a small CMake build of hodyn_msgs; 130 s
# cold, mostly downloads) is set up in the background while cargo works; the interop step waits
# for it. Warm, setup.sh returns at once.
interop_setup_log="$(mktemp)"
interop_setup_pid=""
if [ -x tests/interop/run.sh ]; then
    tests/interop/setup.sh >"$interop_setup_log" 2>&1 &
    interop_setup_pid=$!
fi

echo "== cargo fmt --check"
cargo fmt --all --check

# The opt-in Zenoh backend (feature `zenoh`, docs/zenoh.md) is built, linted and tested here
# too; HODYN_ZENOH=0 leaves it out (no Zenoh build: ~7 min less cold).
zenoh="${HODYN_ZENOH:-1}"
export HODYN_ZENOH="$zenoh"
lint_features=()
[ "$zenoh" = 1 ] && lint_features=(--features zenoh)

# Lints (Cargo.toml [lints]), warnings are errors, on every target: the library and the binary
# may not unwrap; tests, benches and examples may unwrap their own fixtures (each such crate root
# says so with `#![allow(clippy::unwrap_used, clippy::expect_used)]`). One pass: with the Zenoh
# feature it covers every line (the feature only adds code), at the price of checking its ~250
# crates too.
echo "== cargo clippy (all targets, locked, -D warnings${lint_features:+, --features zenoh})"
cargo clippy --all-targets --locked "${lint_features[@]}" -- -D warnings

echo "== cargo test (release, locked)"
cargo test --release --locked

if [ "$zenoh" = 1 ]; then
    # The same binary as the interop suite's Zenoh tests below (both build `--features zenoh`).
    echo "== the node on Zenoh: serving, 5 s at 1 kHz, the demo, latched topics, simulated time, the live checks, a router restart (release build with the zenoh feature)"
    # One test binary for every suite (each would link the Zenoh stack again: ~90 s apiece).
    cargo test --release --locked --features zenoh --test zenoh_backend -- --test-threads=1
else
    echo "== the node on Zenoh: SKIPPED (HODYN_ZENOH=0; docs/zenoh.md)"
fi

# Bounded fuzzing of every target (docs/testing.md): a cold build in its own target dir
# (fuzz/target; 252 s measured on 2 shared cores), then HODYN_FUZZ_SECONDS per target (default
# 20), two at a time. HODYN_FUZZ=0 skips it.
if [ "${HODYN_FUZZ:-1}" = 0 ]; then
    echo "== fuzzing SKIPPED (HODYN_FUZZ=0)"
else
    echo "== fuzzing (tests/fuzz.sh: every libFuzzer target, ${HODYN_FUZZ_SECONDS:-20} s each)"
    tests/fuzz.sh
fi

if [ -n "$interop_setup_pid" ]; then
    echo "== interop tests (Python venv with pinned packages)"
    if ! wait "$interop_setup_pid"; then
        cat "$interop_setup_log" >&2
        echo "tests/interop/setup.sh failed (its output above)" >&2
        exit 1
    fi
    cat "$interop_setup_log"
    tests/interop/run.sh
fi
rm -f "$interop_setup_log"
