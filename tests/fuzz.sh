#!/usr/bin/env bash
# Bounded fuzzing, run by tests/run.sh: builds every libFuzzer target in fuzz/
# and runs each for HODYN_FUZZ_SECONDS (default 20), starting from the committed seeds
# (fuzz/corpus/<target>/ plus the repository's own sample files) and extending a working corpus
# in fuzz/corpus-work/<target>/ (not committed). Exits non-zero on any crash, hang or invariant
# failure and prints the reproducer's path and the command that replays it.
#
#   tests/fuzz.sh                              every target, 20 s each
#   HODYN_FUZZ_SECONDS=600 tests/fuzz.sh       the long run by hand
#   HODYN_FUZZ_TARGETS="urdf fit_csv" tests/fuzz.sh
#
# Plain cargo on stable Rust, no cargo-fuzz: the instrumentation is cargo-fuzz's set of -C flags
# (sancov, 8-bit counters, compare tracing; `--cfg fuzzing`), the build profile `fuzz` in
# fuzz/Cargo.toml keeps a cold build short (see there), and the targets are run directly.
# No sanitizer: hodyn has no unsafe code, so AddressSanitizer would only cost build time and
# halve the executions; panics, overflow checks and debug assertions are what is looked for.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${HODYN_FUZZ_SECONDS:-20}
profile=fuzz
# A separate target dir: instrumented builds share nothing with the normal ones.
export CARGO_TARGET_DIR=${HODYN_FUZZ_TARGET_DIR:-$PWD/fuzz/target}
host=$(rustc -vV | sed -n 's/^host: //p')
# --target even though it is the host: then RUSTFLAGS reach only the target's crates, not build
# scripts and proc macros (which would fail to link against libFuzzer's counters).
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing \
-Cllvm-args=-simplifycfg-branch-fold-threshold=0 -Cllvm-args=-sanitizer-coverage-stack-depth"
bin_dir=$CARGO_TARGET_DIR/$host/$profile

all_targets=(cdr_decode urdf params_file fit_csv pipeline rcl_params joint_states)
read -r -a targets <<<"${HODYN_FUZZ_TARGETS:-${all_targets[*]}}"

# Seeds besides fuzz/corpus/<target>: the sample files the project already has.
seed_dirs() {
    case "$1" in
        urdf) echo robots tests/fixtures/dynamics ;;
        fit_csv) echo tests/fixtures/fit ;;
        params_file) if [ -d launch-configs ]; then echo launch-configs; fi ;;
    esac
}

# libfuzzer-sys compiles libFuzzer (C++) in its build script.
if ! command -v "${CXX:-c++}" >/dev/null 2>&1; then
    echo "fuzz: no C++ compiler (${CXX:-c++}) for libFuzzer; install g++ or set CXX" >&2
    exit 1
fi

total_start=$(date +%s)
echo "== fuzz: building ${targets[*]} (cargo, profile $profile, $CARGO_TARGET_DIR)"
build_start=$(date +%s)
bin_args=()
for target in "${targets[@]}"; do bin_args+=(--bin "$target"); done
# Not --locked: a dependency added to hodyn's Cargo.toml would otherwise stop this build until
# someone refreshes fuzz/Cargo.lock. Cargo keeps every version pinned there and only adds what
# is missing; the warning below says when it had to.
lock_before=$(cksum <fuzz/Cargo.lock)
cargo build --manifest-path fuzz/Cargo.toml --target "$host" --profile "$profile" \
    "${bin_args[@]}"
if [ "$(cksum <fuzz/Cargo.lock)" != "$lock_before" ]; then
    echo "fuzz: WARNING: fuzz/Cargo.lock was out of date with Cargo.toml and has been updated; commit it"
fi
build_seconds=$(($(date +%s) - build_start))
echo "fuzz: build took ${build_seconds} s"

# One libFuzzer process per target, HODYN_FUZZ_JOBS (default: the core count) at a time; each
# runs single-threaded for its full HODYN_FUZZ_SECONDS.
jobs=${HODYN_FUZZ_JOBS:-$(nproc)}
log_of() { echo "$CARGO_TARGET_DIR/fuzz-$1.log"; }
run_target() {
    local target=$1 log status=0
    log=$(log_of "$target")
    local work=fuzz/corpus-work/$target artifacts=fuzz/artifacts/$target/
    mkdir -p "$work" "fuzz/corpus/$target" "$artifacts"
    read -r -a seeds <<<"$(seed_dirs "$target")"
    # -timeout: one input taking over 10 s is a finding (a hang), not something to wait out.
    "$bin_dir/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -artifact_prefix="$artifacts" -print_final_stats=1 \
        "$work" "fuzz/corpus/$target" "${seeds[@]}" >"$log" 2>&1 || status=$?
    echo "$status" >"$log.status"
}
runs_start=$(date +%s)
echo "== fuzz: ${#targets[@]} targets × ${seconds} s, ${jobs} at a time"
for target in "${targets[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
    echo "fuzz: running $target"
    run_target "$target" &
done
wait
runs_seconds=$(($(date +%s) - runs_start))

failed=()
for target in "${targets[@]}"; do
    log=$(log_of "$target")
    status=$(cat "$log.status" 2>/dev/null || echo "?")
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 || true)
    cov=$(sed -n 's/.* cov: \([0-9]*\) .*/\1/p' <<<"$done_line")
    features_seen=$(sed -n 's/.* ft: \([0-9]*\) .*/\1/p' <<<"$done_line")
    corpus=$(sed -n 's/.* corp: \([0-9]*\/[0-9A-Za-z]*\) .*/\1/p' <<<"$done_line")
    echo "fuzz: $target: ${execs:-?} executions, coverage ${cov:-?} edges / ${features_seen:-?} features, corpus ${corpus:-?}, exit $status"
    if [ "$status" != 0 ]; then
        failed+=("$target")
        grep -E 'panicked at|ERROR: libFuzzer|SUMMARY' "$log" | head -5 || true
        grep -A3 'panicked at' "$log" | head -8 || true
        reproducer=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
        echo "fuzz: $target FAILED; reproducer: ${reproducer:-none written (see $log)}"
        if [ -n "$reproducer" ]; then
            echo "fuzz:   replay with: $bin_dir/$target $reproducer"
        fi
        echo "fuzz:   full log: $log"
    fi
done

echo "fuzz: total $(($(date +%s) - total_start)) s (build ${build_seconds} s, runs ${runs_seconds} s: ${#targets[@]} targets × ${seconds} s, ${jobs} at a time)"
if [ "${#failed[@]}" -ne 0 ]; then
    echo "fuzz: FAILED: ${failed[*]}"
    exit 1
fi
echo "fuzz: ${#targets[@]} passed, 0 failed"
