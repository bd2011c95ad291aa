#!/usr/bin/env bash
# The whole test suite: what README calls "the test command" and what .ci/run executes.
# Sets up everything it needs itself (Rust via cargo, Python interop venv when present).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo test (release, locked)"
cargo test --release --locked

# Bounded fuzzing of every target (README "Fuzzing"): a cold build in its own target dir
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
