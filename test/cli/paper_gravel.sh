#!/usr/bin/env bash
# The paper's comparison on gravel with soft soles: closed loop the walk completes with a
# small COM error; open loop (stabilizer off) it clearly does worse (falls or >= 3x the
# COM error). The same scenario and seed give the same summary (wall-clock fields aside).
# Usage: paper_gravel.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
scenario="$config/scenarios/paper_gravel.yaml"
field() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

"$sim" --scenario "$scenario" --seed 7 --summary "$tmp/a.json" --quiet; rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: closed loop exit $rc"; cat "$tmp/a.json"; exit 1; }
[[ $(field "$tmp/a.json" fell) == False ]] || { echo "FAIL: fell"; exit 1; }
[[ $(field "$tmp/a.json" steps_completed) == 4 ]] || { echo "FAIL: steps"; cat "$tmp/a.json"; exit 1; }
closed=$(field "$tmp/a.json" com_error_rms_m)
/usr/bin/python3 -c "import sys; sys.exit(0 if float('$closed') <= 0.02 else 1)" ||
  { echo "FAIL: com_error_rms_m $closed > 0.02"; exit 1; }

"$sim" --scenario "$scenario" --seed 7 --summary "$tmp/open.json" --quiet --open-loop
open_fell=$(field "$tmp/open.json" fell); open_err=$(field "$tmp/open.json" com_error_rms_m)
/usr/bin/python3 -c "import sys; sys.exit(0 if '$open_fell' == 'True' or float('$open_err') >= 3 * float('$closed') else 1)" ||
  { echo "FAIL: open loop not clearly worse: fell $open_fell, com error $open_err vs $closed"; exit 1; }

"$sim" --scenario "$scenario" --seed 7 --summary "$tmp/b.json" --quiet
strip() { grep -vE '"(wall_time_s|realtime_factor|tick_time_median_us|tick_time_max_us|tick_time_p99_us|physics_wall_time_s)"' "$1"; }
diff <(strip "$tmp/a.json") <(strip "$tmp/b.json") || { echo "FAIL: same seed, different summary"; exit 1; }
echo "ok: closed loop com error $closed m; open loop fell=$open_fell com error $open_err m; reproducible"
