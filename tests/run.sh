#!/usr/bin/env bash
# The whole test suite: what README calls "the test command" and what .ci/run executes.
# Sets up everything it needs itself (Rust via cargo, Python interop venv when present).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all --check

# Lints (Cargo.toml [lints]), warnings are errors: the library and the binary as configured;
# then every target, where tests, benches and examples may unwrap their own fixtures (clippy.toml
# allows it inside #[test] functions only, not in their helpers).
# The opt-in Zenoh backend (feature `zenoh`, docs/zenoh.md) is linted with the rest: checking it
# costs a few minutes; building it in release more than doubles the cold build, so its live
# tests run only with HODYN_ZENOH=1 (below, and in the interop suite).
echo "== cargo clippy (library and binary, with the zenoh feature, locked, -D warnings)"
cargo clippy --lib --bins --locked --features zenoh -- -D warnings
echo "== cargo clippy (all targets, with the zenoh feature, locked, -D warnings; unwrap/expect allowed in test code)"
cargo clippy --all-targets --locked --features zenoh -- -D warnings -A clippy::unwrap_used -A clippy::expect_used

echo "== cargo test (release, locked)"
cargo test --release --locked

if [ "${HODYN_ZENOH:-0}" = 1 ]; then
    echo "== the node on Zenoh (HODYN_ZENOH=1: release build with the zenoh feature)"
    cargo test --release --locked --features zenoh --test zenoh_node
else
    echo "== the node on Zenoh: not run (HODYN_ZENOH=1 runs it; docs/zenoh.md)"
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

if [ -x tests/interop/run.sh ]; then
    echo "== interop tests (Python venv with pinned packages)"
    tests/interop/run.sh
fi
