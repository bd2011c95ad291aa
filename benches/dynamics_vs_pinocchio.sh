#!/usr/bin/env bash
# hodyn's dynamics bench and Pinocchio's timings on the same Panda URDF, in one run, so the README
# table compares numbers taken side by side. Needs the interop venv (tests/interop/setup.sh).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
tests/interop/setup.sh > /dev/null
# shellcheck source=../tests/interop/env.sh
. tests/interop/env.sh
panda="$(python -c 'import sys; sys.path.insert(0, "tests/interop"); from conftest import example_robot_data_dir as d; print(d() / "panda_description/urdf/panda.urdf")')"
echo "== hodyn (criterion), Panda from $panda"
HODYN_BENCH_PANDA="$panda" cargo bench --locked --bench dynamics -- --noplot 2>&1 | grep -E "^[a-z0-9_/ -]+$|time:" 
echo "== Pinocchio (Python bindings), same URDF, same run"
python benches/pinocchio_timing.py
