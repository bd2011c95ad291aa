#!/usr/bin/env bash
# Rebuilds every sample bag from bags/manifest.txt: its input (`hodyn synth` with the listed
# arguments, default the name as the scenario) as bags/<name>.mcap and its expected replay
# output (`hodyn replay` with the listed params file) as bags/<name>.expected.mcap. Deterministic: unchanged code gives unchanged bytes.
# Run after changing the pipeline's numerics on purpose, review the diff of `cargo test --test
# replay_bags` first, and commit the new files.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
cargo build --release --quiet
target_dir="${CARGO_TARGET_DIR:-$repo/target}"
bin="$target_dir/release/hodyn"
grep -v '^#' bags/manifest.txt | while read -r name params synth_args; do
    [ -n "$name" ] || continue
    # shellcheck disable=SC2086 # the synth arguments are words
    "$bin" synth ${synth_args:-$name} --out "bags/$name.mcap"
    "$bin" replay "bags/$name.mcap" --config "$params" --out "bags/$name.expected.mcap"
done
du -ch bags/*.mcap | tail -1
