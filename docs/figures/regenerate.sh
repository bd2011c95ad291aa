#!/usr/bin/env bash
# Regenerates the figures of docs/validation.md and the README (docs/figures/*.png) and the
# Table 1 printout (docs/figures/table1.txt) from the committed sample inputs under bags/: each
# input-only bag is replayed by `hodyn plot` with its params file (bags/manifest.txt) and
# drawn. Deterministic inputs, so only a change in the pipeline or the plot code changes the
# figures.
# Run from anywhere; commit the changed files.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$repo"
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-$repo/target}/release/hodyn"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# scenario -> the figure groups docs/validation.md shows
declare -A groups=(
    [fanuc-rotation]="kinematics higher_derivatives energies"
    [fanuc-sudden-stop]="kinematics higher_derivatives energies"
    [two-tr]="kinematics higher_derivatives torques"
    [noisy]="higher_derivatives"
)
grep -v '^#' bags/manifest.txt | while read -r scenario params; do
    [ -n "$scenario" ] || continue
    [ -n "${groups[$scenario]:-}" ] || continue
    "$bin" plot "bags/$scenario.mcap" --config "$params" --out "$work/$scenario" >/dev/null
    for group in ${groups[$scenario]}; do
        cp "$work/$scenario/$group.png" "docs/figures/$scenario-$group.png"
    done
done
"$bin" fit tests/fixtures/fit/table1.csv --end snap=0 --basis global >docs/figures/table1.txt
ls docs/figures
