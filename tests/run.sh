#!/usr/bin/env bash
# The whole test suite: what README calls "the test command" and what .ci/run executes.
# Sets up everything it needs itself (Rust via cargo, Python interop venv when present).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo test (release, locked)"
cargo test --release --locked

echo "== fuzzing (tests/fuzz.sh: every cargo-fuzz target, HODYN_FUZZ_SECONDS each, default 20)"
tests/fuzz.sh

if [ -x tests/interop/run.sh ]; then
    echo "== interop tests (Python venv with pinned packages)"
    tests/interop/run.sh
fi
