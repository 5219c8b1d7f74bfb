#!/usr/bin/env bash
# README command 1: install what is missing, build, and run the main job: HRP-4 walking the
# paper's experiment (4 steps over 20 cm, SSP 1 s, DSP 2 s) on 10/20 mm gravel with soft
# soles, closed loop. Writes runs/paper_gravel/{walk.lcmlog, summary.json, plots/}.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${SOFTWALK_BUILD_DIR:-build}"
out_dir="runs/paper_gravel"

tools/setup-deps.sh
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" --target softwalk-sim softwalk-log-export
mkdir -p "$out_dir"
"$build_dir/sim/softwalk-sim" --scenario config/scenarios/paper_gravel.yaml --seed 1 \
  --log "$out_dir/walk.lcmlog" --summary "$out_dir/summary.json"
"$build_dir/tools/softwalk-plot" "$out_dir/walk.lcmlog" --out "$out_dir/plots"
echo "log:     $out_dir/walk.lcmlog"
echo "summary: $out_dir/summary.json"
echo "plots:   $out_dir/plots/fig8.png (and one PNG per panel)"
cat "$out_dir/summary.json"
