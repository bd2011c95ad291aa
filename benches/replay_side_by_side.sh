#!/usr/bin/env bash
# The replay benchmark side by side in one run: the criterion bench `replay` (7 joints,
# 20 000 samples, spline-only and full dynamics, MCAP read + write), then
# benches/replay_rosbags_scipy.py (rosbags + scipy, a window refit per sample) on the same input
# bag, and the ratios. Python: tests/interop/.venv (made by tests/interop/setup.sh if missing).
# Environment: CRITERION_ARGS (default "--warm-up-time 2 --measurement-time 8").
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
venv="$repo/tests/interop/.venv"
[ -x "$venv/bin/python" ] || tests/interop/setup.sh
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
input="$work/input.mcap"
# shellcheck disable=SC2086
HODYN_REPLAY_BENCH_INPUT="$input" cargo bench --bench replay -- ${CRITERION_ARGS:---warm-up-time 2 --measurement-time 8} \
    2>&1 | tee "$work/criterion.txt"
python_line="$("$venv/bin/python" benches/replay_rosbags_scipy.py "$input" "$work/python-out")"
echo "$python_line"
python_rate="$(sed -E 's/.*= ([0-9.]+) samples\/s.*/\1/' <<<"$python_line")"
# Criterion's middle estimate of each replay bench, in samples/s.
rate() {
    awk -v name="replay_7_joints/$1" '
        $0 ~ "^"name"$" { found = 1; next }
        found && /thrpt:/ {
            gsub(/\[|\]/, ""); value = $4; unit = $5
            if (unit ~ /^Kelem/) value *= 1e3; else if (unit ~ /^Melem/) value *= 1e6
            printf "%.0f\n", value; exit
        }' "$work/criterion.txt"
}
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
for bench in spline_only full_dynamics; do
    rust_rate="$(rate "$bench")"
    awk -v b="$bench" -v r="$rust_rate" -v p="$python_rate" \
        'BEGIN { printf "%-14s hodyn %8.0f samples/s  rosbags+scipy %6.0f samples/s  ratio %.0f×\n", b, r, p, r / p }'
done
