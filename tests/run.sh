#!/usr/bin/env bash
# The whole test suite: what README calls "the test command" and what .ci/run executes.
# Sets up everything it needs itself (Rust via cargo, Python interop venv when present).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo test (release, locked)"
cargo test --release --locked

# The fuzz targets' instrumented build costs ~8 min cold on 2 cores, which would push the suite
# past its 20-minute budget; it runs when asked (HODYN_FUZZ=1), see README "Fuzzing".
if [ "${HODYN_FUZZ:-0}" = 1 ]; then
    echo "== fuzzing (tests/fuzz.sh: every cargo-fuzz target, HODYN_FUZZ_SECONDS each, default 20)"
    tests/fuzz.sh
else
    echo "== fuzzing skipped (set HODYN_FUZZ=1 to build and run every cargo-fuzz target)"
fi

if [ -x tests/interop/run.sh ]; then
    echo "== interop tests (Python venv with pinned packages)"
    tests/interop/run.sh
fi
