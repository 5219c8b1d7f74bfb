#!/usr/bin/env bash
# README command 1: install what is missing, build, and run the main job.
# The main job is the standing scenario: HRP-4 holds half-sitting for 10 s in MuJoCo behind
# the controller's HAL; the summary goes to runs/standing/summary.json.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${SOFTWALK_BUILD_DIR:-build}"
out_dir="runs/standing"

tools/setup-deps.sh
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" --target softwalk-sim
mkdir -p "$out_dir"
"$build_dir/sim/softwalk-sim" --scenario config/scenarios/standing.yaml --seed 1 \
  --summary "$out_dir/summary.json"
echo "summary: $out_dir/summary.json"
cat "$out_dir/summary.json"
