#!/usr/bin/env bash
# Whole-process replay throughput (docs/benchmarks.md "Replay throughput"), side by side in one run:
#   1. the input: SAMPLES (default 200 000) JointAccelerations of 7 joints at 1 kHz, written by the
#      Python mcap-ros2-support writer (benches/write_input_bag.py), as a user's own tooling would;
#   2. `hodyn replay` of it, RUNS times (default 5) each, spline-only and with the arm7 model (full
#      dynamics), timed with /usr/bin/time (wall clock of the whole process: start, read, pipeline,
#      zstd MCAP write, exit); the median per case;
#   3. the same job written with rosbags + scipy (benches/replay_rosbags_scipy.py) on the first
#      PYTHON_SAMPLES (default 20 000) samples of the same bag (its own in-process rate: imports and
#      start-up excluded, which favours it);
#   4. the ratios, and the median CPU seconds of each case (user + system, all threads: the work
#      done, which a loaded machine changes less than the wall time).
# INPUT=joint-states writes sensor_msgs/JointState (20-bit encoder positions of the same motion,
# on /joint_states) instead and replays it with `input.type: joint_states`; the rosbags + scipy
# comparison, which reads accelerations, is then not run.
# COMPRESSIONS (default "zstd zstd:-10 lz4 none") lists the output chunk compressions to time
# (`--compression` values), each run interleaved with the others so all see the same load.
# COMPARE="LABEL=/path/to/other/hodyn ..." adds those binaries' runs (default compression), for
# before/after figures of one run (a bare path is labelled "compare"). Each run writes a new
# output file (the previous one is deleted first, untimed: truncating a large file costs the
# kernel time that is not the replay's). Python: tests/interop/.venv (made by
# tests/interop/setup.sh if missing).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
samples="${SAMPLES:-200000}"
runs="${RUNS:-5}"
python_samples="${PYTHON_SAMPLES:-20000}"
venv="$repo/tests/interop/.venv"
[ -x "$venv/bin/python" ] || tests/interop/setup.sh
cargo build --release --locked --quiet
hodyn="$repo/target/release/hodyn"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
input="$work/input.mcap"
input_kind="${INPUT:-joint-accelerations}"
case "$input_kind" in
    joint-accelerations) writer_flags=() input_type_line="" ;;
    joint-states) writer_flags=(--joint-states) input_type_line="    input.type: joint_states" ;;
    *) echo "INPUT must be joint-accelerations or joint-states, not $input_kind" >&2; exit 2 ;;
esac
"$venv/bin/python" benches/write_input_bag.py "$input" --samples "$samples" "${writer_flags[@]}" >/dev/null
cat >"$work/spline-only.yaml" <<EOF
/**:
  ros__parameters:
    joints: [j1, j2, j3, j4, j5, j6, j7]
$input_type_line
EOF
cat >"$work/full-dynamics.yaml" <<EOF
/**:
  ros__parameters:
    robot_description_file: $repo/tests/fixtures/dynamics/arm7.urdf
    gravity: [0.0, 0.0, -9.81]
$input_type_line
EOF

# Elapsed seconds of one whole `hodyn replay` process; its CPU seconds (user + system, all
# threads) go to $work/cpu-<label> (appended), its output size to $work/size-<label>.
time_replay() {
    local binary="$1" config="$2" label="$3"
    shift 3
    rm -f "$work/out.mcap"
    /usr/bin/time -f "%e %U %S" -o "$work/time.txt" \
        "$binary" replay "$input" --config "$config" --out "$work/out.mcap" "$@" \
        >/dev/null 2>"$work/stderr.txt" || { cat "$work/stderr.txt" >&2; exit 1; }
    stat -c %s "$work/out.mcap" >"$work/size-$label"
    tail -n 1 "$work/time.txt" | awk '{ print $2 + $3 }' >>"$work/cpu-$label"
    tail -n 1 "$work/time.txt" | awk '{ print $1 }'
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

compressions=(${COMPRESSIONS:-zstd zstd:-10 lz4 none})
variants=()
for c in "${compressions[@]}"; do variants+=("hodyn --compression $c"); done
declare -A compare_binary
for entry in ${COMPARE:-}; do
    label="compare"
    [[ "$entry" == *=* ]] && label="${entry%%=*}"
    compare_binary["$label"]="${entry#*=}"
    variants+=("$label")
done
load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
declare -A times
for case in spline-only full-dynamics; do
    for ((run = 0; run < runs; run++)); do
        for variant in "${variants[@]}"; do
            label="$case-${variant// /_}"
            if [ -n "${compare_binary[$variant]:-}" ]; then
                t="$(time_replay "${compare_binary[$variant]}" "$work/$case.yaml" "$label")"
            else
                t="$(time_replay "$hodyn" "$work/$case.yaml" "$label" --compression "${variant##* }")"
            fi
            times["$case|$variant"]+="$t "
        done
    done
done

if [ "$input_kind" = joint-accelerations ]; then
    python_line="$("$venv/bin/python" benches/replay_rosbags_scipy.py "$input" "$work/python-out" --limit "$python_samples")"
    python_rate="$(sed -E 's/.*= ([0-9.]+) samples\/s.*/\1/' <<<"$python_line")"
else
    python_line="rosbags + scipy: not run (it reads accelerations)"
    python_rate=0
fi

echo "input: $samples $input_kind samples x 7 joints (mcap-ros2-support writer), $(stat -c %s "$input") B"
echo "machine: $(nproc) CPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load average $load_start at the start, $(cut -d' ' -f1-3 /proc/loadavg) at the end"
echo "$python_line"
for case in spline-only full-dynamics; do
    for variant in "${variants[@]}"; do
        label="$case-${variant// /_}"
        # shellcheck disable=SC2086
        med="$(printf '%s\n' ${times["$case|$variant"]} | median)"
        cpu="$(median <"$work/cpu-$label")"
        awk -v c="$case" -v l="$variant" -v s="$samples" -v m="$med" -v p="$python_rate" \
            -v bytes="$(cat "$work/size-$label")" -v all="${times["$case|$variant"]}" -v cpu="$cpu" \
            'BEGIN { r = s / m; x = (p > 0) ? sprintf("%5.0fx", r / p) : "    -"; printf "%-14s %-26s median %6.3f s = %7.0f samples/s  %s rosbags+scipy  out %4.0f B/sample  CPU %5.2f s  runs: %s\n", c, l, m, r, x, bytes / s, cpu, all }'
    done
done
