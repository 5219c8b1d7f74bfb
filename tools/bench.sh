#!/usr/bin/env bash
# The speed figures in one run (docs/performance.md): the controller tick against one
# forward-kinematics pass (Google Benchmark, medians of repetitions run in random
# interleaved order, so that a drift of the machine hits both alike), and the harness's
# real-time factor and tick time on standing and paper_gravel with soft soles (medians of
# --runs runs, one after the other, each right after its own FK measurement, which its
# tick-time ratio uses; all on core 0). Prints a markdown table with the CPU model and
# the load; run it on an otherwise idle machine.
#   tools/bench.sh [--runs N] [--repetitions N] [--build DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=3; reps=10; build="${SOFTWALK_BUILD_DIR:-build}"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --repetitions) reps="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "bench.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$runs" =~ ^[1-9][0-9]*$ && "$reps" =~ ^[1-9][0-9]*$ ]] ||
  { echo "bench.sh: --runs and --repetitions take a positive integer" >&2; exit 2; }
bench="$build/test/softwalk-bench"; sim="$build/sim/softwalk-sim"
for exe in "$bench" "$sim"; do
  [[ -x "$exe" ]] || { echo "bench.sh: $exe not built (cmake --build $build)" >&2; exit 2; }
done
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
echo "bench.sh: benchmarks ($reps repetitions)..." >&2
taskset -c 0 "$bench" --benchmark_filter='BM_ForwardKinematicsAndJacobians|BM_ControlTick/|BM_WholeBodyIK' \
  --benchmark_repetitions="$reps" --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
  --benchmark_format=json --benchmark_out="$tmp/bench.json" --benchmark_out_format=json >/dev/null
for sc in standing paper_gravel; do
  for ((k = 1; k <= runs; k++)); do
    echo "bench.sh: $sc run $k of $runs..." >&2
    taskset -c 0 "$bench" --benchmark_filter='^BM_ForwardKinematicsAndJacobians$' --benchmark_repetitions=3 \
      --benchmark_report_aggregates_only=true --benchmark_format=json --benchmark_out="$tmp/fk.$sc.$k.json" \
      --benchmark_out_format=json >/dev/null
    taskset -c 0 "$sim" --scenario "config/scenarios/$sc.yaml" --seed 1 --quiet \
      --summary "$tmp/$sc.$k.json" >/dev/null
  done
done
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

python3 - "$tmp" "$runs" "$reps" "$cpu" "$load_before" "$load_after" <<'PY'
import json, statistics, sys
tmp, runs, reps, cpu, load_before, load_after = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), *sys.argv[4:]
def medians(path, reps):
    out = {}
    for b in json.load(open(path))["benchmarks"]:
        # Medians of the repetitions (a single repetition reports no aggregate: its run).
        if b.get("aggregate_name") == "median" or (b.get("run_type") == "iteration" and reps == 1):
            scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
            out[b["run_name"].split("/")[0]] = b["real_time"] * scale
    return out
bench = medians(f"{tmp}/bench.json", reps)
fk = bench["BM_ForwardKinematicsAndJacobians"]
print(f"CPU: {cpu}; load average before {load_before}, after {load_after}\n")
print("| benchmark (median) | us | x FK |")
print("|---|---|---|")
for name in ("BM_ForwardKinematicsAndJacobians", "BM_ControlTick", "BM_WholeBodyIKClosedForm", "BM_WholeBodyIK"):
    if name in bench:
        print(f"| {name} | {bench[name]:.2f} | {bench[name] / fk:.1f} |")
print(f"\n| harness, seed 1, median of {runs} on one core | real-time factor | tick median us | tick p99 us | FK us | p99 x FK | closed-form share |")
print("|---|---|---|---|---|---|---|")
for sc in ("standing", "paper_gravel"):
    s = [json.load(open(f"{tmp}/{sc}.{k}.json")) for k in range(1, runs + 1)]
    fks = [medians(f"{tmp}/fk.{sc}.{k}.json", 3)["BM_ForwardKinematicsAndJacobians"] for k in range(1, runs + 1)]
    med = lambda key: statistics.median(x[key] for x in s)
    ratio = statistics.median(x["tick_time_p99_us"] / f for x, f in zip(s, fks))
    print(f"| {sc} | {med('realtime_factor'):.1f} | {med('tick_time_median_us'):.1f} | "
          f"{med('tick_time_p99_us'):.1f} | {statistics.median(fks):.2f} | {ratio:.1f} | {med('ik_closed_form_share'):.3f} |")
PY
