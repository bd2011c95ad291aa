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
echo "== cargo clippy (library and binary, locked, -D warnings)"
cargo clippy --lib --bins --locked -- -D warnings
echo "== cargo clippy (all targets, locked, -D warnings; unwrap/expect allowed in test code)"
cargo clippy --all-targets --locked -- -D warnings -A clippy::unwrap_used -A clippy::expect_used

echo "== cargo test (release, locked)"
cargo test --release --locked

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
