#!/usr/bin/env bash
# Bounded fuzzing (issue 6 item 5): builds every cargo-fuzz target in fuzz/ and runs each for
# HODYN_FUZZ_SECONDS (default 20) with libFuzzer, starting from the committed seeds
# (fuzz/corpus/<target>/ plus the repository's own sample files) and extending a working corpus
# in fuzz/corpus-work/<target>/ (not committed). Exits non-zero on any crash, hang or invariant
# failure and prints the reproducer's path.
#
#   tests/fuzz.sh                              every target, 20 s each
#   HODYN_FUZZ_SECONDS=600 tests/fuzz.sh       the long run by hand
#   HODYN_FUZZ_TARGETS="urdf fit_csv" tests/fuzz.sh
#
# Only stable Rust is available here: RUSTC_BOOTSTRAP=1 lets it take cargo-fuzz's -Z flags.
# No sanitizer: hodyn has no unsafe code, so AddressSanitizer would only cost build time and
# halve the executions; panics, overflow checks and debug assertions are what is looked for.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${HODYN_FUZZ_SECONDS:-20}
export RUSTC_BOOTSTRAP=1
# A separate target dir: instrumented builds share nothing with the normal ones.
export CARGO_TARGET_DIR=${HODYN_FUZZ_TARGET_DIR:-$PWD/fuzz/target}
build_flags=(--sanitizer none --debug-assertions)

if ! command -v cargo-fuzz >/dev/null 2>&1; then
    echo "== installing cargo-fuzz (crates.io)"
    cargo install cargo-fuzz --locked --version 0.13.2
fi

all_targets=(cdr_decode urdf params_file fit_csv pipeline rcl_params)
read -r -a targets <<<"${HODYN_FUZZ_TARGETS:-${all_targets[*]}}"

# Seeds besides fuzz/corpus/<target>: the sample files the project already has.
seed_dirs() {
    case "$1" in
        urdf) echo robots tests/fixtures/dynamics ;;
        fit_csv) echo tests/fixtures/fit ;;
        params_file) if [ -d launch-configs ]; then echo launch-configs; fi ;;
    esac
}

total_start=$(date +%s)
echo "== fuzz: building ${targets[*]} (cargo fuzz, ${build_flags[*]})"
build_start=$(date +%s)
for target in "${targets[@]}"; do
    cargo fuzz build "${build_flags[@]}" "$target"
done
build_seconds=$(($(date +%s) - build_start))
echo "fuzz: build took ${build_seconds} s"

failed=()
for target in "${targets[@]}"; do
    work=fuzz/corpus-work/$target
    artifacts=fuzz/artifacts/$target/
    mkdir -p "$work" "fuzz/corpus/$target" "$artifacts"
    log=$CARGO_TARGET_DIR/fuzz-$target.log
    read -r -a seeds <<<"$(seed_dirs "$target")"
    echo "== fuzz: $target for ${seconds} s"
    set +e
    # -timeout: one input taking over 10 s is a finding (a hang), not something to wait out.
    cargo fuzz run "${build_flags[@]}" "$target" \
        "$work" "fuzz/corpus/$target" "${seeds[@]}" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -artifact_prefix="$artifacts" -print_final_stats=1 >"$log" 2>&1
    status=$?
    set -e
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 || true)
    cov=$(sed -n 's/.* cov: \([0-9]*\) .*/\1/p' <<<"$done_line")
    features_seen=$(sed -n 's/.* ft: \([0-9]*\) .*/\1/p' <<<"$done_line")
    corpus=$(sed -n 's/.* corp: \([0-9]*\/[0-9A-Za-z]*\) .*/\1/p' <<<"$done_line")
    echo "fuzz: $target: ${execs:-?} executions, coverage ${cov:-?} edges / ${features_seen:-?} features, corpus ${corpus:-?}, exit $status"
    if [ "$status" -ne 0 ]; then
        failed+=("$target")
        grep -E 'panicked at|ERROR: libFuzzer|SUMMARY' "$log" | head -5 || true
        grep -A3 'panicked at' "$log" | head -8 || true
        reproducer=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
        echo "fuzz: $target FAILED; reproducer: ${reproducer:-none written (see $log)}"
        [ -n "$reproducer" ] && echo "fuzz:   replay with: RUSTC_BOOTSTRAP=1 cargo fuzz run ${build_flags[*]} $target $reproducer"
        echo "fuzz:   full log: $log"
    fi
done

echo "fuzz: total $(($(date +%s) - total_start)) s (build ${build_seconds} s, ${#targets[@]} targets × ${seconds} s)"
if [ "${#failed[@]}" -ne 0 ]; then
    echo "fuzz: FAILED: ${failed[*]}"
    exit 1
fi
echo "fuzz: ${#targets[@]} passed, 0 failed"
