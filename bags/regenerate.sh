#!/usr/bin/env bash
# Rebuilds every sample bag from bags/manifest.txt: the scenario's input (`hodyn synth`) as
# bags/<scenario>.mcap and its expected replay output (`hodyn replay` with the listed params
# file) as bags/<scenario>.expected.mcap. Deterministic: unchanged code gives unchanged bytes.
# Run after changing the pipeline's numerics on purpose, review the diff of `cargo test --test
# replay_bags` first, and commit the new files.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
cargo build --release --quiet
target_dir="${CARGO_TARGET_DIR:-$repo/target}"
bin="$target_dir/release/hodyn"
grep -v '^#' bags/manifest.txt | while read -r scenario params; do
    [ -n "$scenario" ] || continue
    "$bin" synth "$scenario" --out "bags/$scenario.mcap"
    "$bin" replay "bags/$scenario.mcap" --config "$params" --out "bags/$scenario.expected.mcap"
done
du -ch bags/*.mcap | tail -1
