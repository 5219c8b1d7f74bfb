#!/usr/bin/env bash
# Runs the paper's scenarios closed loop and open loop over N seeds and writes a markdown
# table of completion rate, median com_error_rms_m and median max_tilt_deg.
#   tools/results_table.sh [--seeds N] [--jobs J] [--out FILE] [--build DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=10; jobs=2; out=docs/results.md; build="${SOFTWALK_BUILD_DIR:-build}"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,4p' "$0"; exit 0 ;;
    *) echo "results_table.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
sim="$build/sim/softwalk-sim"
[[ -x "$sim" ]] || { echo "results_table.sh: $sim not built (run tools/quickstart.sh first)" >&2; exit 2; }
scenarios=(paper_flat paper_gravel plank_to_gravel brisk_gravel)
runs=$(mktemp -d); trap 'rm -rf "$runs"' EXIT

jobs_list="$runs/jobs.txt"
for sc in "${scenarios[@]}"; do
  for mode in closed open; do
    for ((s = 1; s <= seeds; s++)); do echo "$sc $mode $s"; done
  done
done > "$jobs_list"
total=$(wc -l < "$jobs_list")
echo "results_table.sh: $total runs, $jobs at a time" >&2
run_one() {
  local sc="$1" mode="$2" seed="$3" flag=""
  [[ "$mode" == open ]] && flag="--open-loop"
  "$4" --scenario "config/scenarios/$sc.yaml" --seed "$seed" $flag --quiet \
    --summary "$5/$sc.$mode.$seed.json" >/dev/null 2>&1 || true
  echo "done $sc $mode $seed" >&2
}
export -f run_one
xargs -P "$jobs" -L 1 bash -c 'run_one "$0" "$1" "$2" "'"$sim"'" "'"$runs"'"' < "$jobs_list"

/usr/bin/python3 - "$runs" "$out" "$seeds" "${scenarios[@]}" <<'PY'
import json, statistics, sys, glob, os, datetime
runs, out, seeds, scenarios = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
rows = []
for sc in scenarios:
    for mode in ("closed", "open"):
        files = sorted(glob.glob(os.path.join(runs, f"{sc}.{mode}.*.json")))
        data = [json.load(open(f)) for f in files]
        done = sum(1 for d in data if d.get("completed"))
        med = lambda k: statistics.median(d[k] for d in data) if data else float("nan")
        rows.append((sc, "closed loop" if mode == "closed" else "open loop (--open-loop)",
                     f"{done}/{len(data)}", med("com_error_rms_m"), med("max_tilt_deg"),
                     med("zmp_error_rms_m"), statistics.median(d["steps_completed"] for d in data)))
# The hand-written sections after the table (analysis, the CAN HAL run) are kept.
kept = ""
if os.path.exists(out):
    old = open(out).read()
    if "\n## " in old:
        kept = old[old.index("\n## "):]
with open(out, "w") as f:
    f.write("# Results: the paper's experiment in simulation\n\n")
    f.write(f"Made by `tools/results_table.sh` ({seeds} seeds each, {datetime.date.today()}). "
            "Each seed changes the gravel bed and the sensor noise. `completed`: the walk finished "
            "without a fall or a failsafe. Medians over the seeds; `com_error_rms_m` is the RMS "
            "horizontal distance between the simulator's true COM and the WPG reference over the "
            "walk (for a fall, up to the fall).\n\n")
    f.write("| scenario | controller | completed | median com_error_rms_m | median max_tilt_deg | median zmp_error_rms_m | median steps |\n")
    f.write("|---|---|---|---|---|---|---|\n")
    for r in rows:
        f.write(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.4f} | {r[4]:.2f} | {r[5]:.4f} | {r[6]:g} |\n")
    f.write(kept)
print(open(out).read())
PY
