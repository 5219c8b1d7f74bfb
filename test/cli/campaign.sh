#!/usr/bin/env bash
# softwalk-campaign end to end: a small real campaign (8 tasks of 0.3 s), spec errors (exit
# code 2 and a one-line message), a campaign killed while its tasks run and resumed (only
# the unfinished tasks run again), the Slurm script run by hand for two array ids (the same
# summaries as the local run but for the wall-clock keys), and the aggregate files.
# Usage: campaign.sh SIM CONFIG_DIR (the tool is found next to SIM: build/tools/).
set -u
sim="$1"; config="$2"
tools="$(cd "$(dirname "$sim")/../tools" 2>/dev/null && pwd)"
campaign="$tools/softwalk-campaign"
py=/usr/bin/python3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
unset SOFTWALK_SIM  # the tool finds softwalk-sim in ../sim/ of the build tree

fail() { echo "FAIL: $*"; exit 1; }
[[ -x "$campaign" ]] || fail "$campaign not built"
command -v parallel >/dev/null || fail "GNU parallel not installed (tools/setup-deps.sh)"
"$campaign" --help > help.txt 2>&1 || fail "--help exit code"
grep -q "usage: softwalk-campaign" help.txt || fail "--help text"

standing="$config/scenarios/standing.yaml"
cat > small.yaml <<EOF
name: small
scenarios: [$standing]
seeds: [1, 2]
set:
  duration_s: 0.3
  sensor_noise: {ft_force_std_N: 1.0, imu_gyro_std_radps: 0.005}
variants:
  - name: stabilized
  - name: open_loop
    args: [--open-loop]
grid:
  - name: lag
    values: [0.09, 0.13]
    set: {controller.zmp_com.zmp_lag_s: "\${lag}"}
plots:
  - {name: success, x: lag, series: variant}
  - {name: tilt, x: lag, series: variant, y: {median: max_tilt_deg}}
threshold: {axis: lag, rate: 0.95}
EOF

# --- a small real campaign
"$campaign" small.yaml --out "$tmp/run" --jobs 2 > run.txt 2>&1 || { cat run.txt; fail "campaign exit code"; }
for f in campaign.json results.csv results.md plots/success.png plots/tilt.png joblog.txt; do
  [[ -s "run/$f" ]] || fail "run/$f missing"
done
rows=$(($(wc -l < run/results.csv) - 1))
[[ $rows -eq 8 ]] || fail "results.csv has $rows rows, expected 8"
[[ $(cut -d, -f6 run/results.csv | grep -c '^completed$') -eq 8 ]] || fail "not 8 completed tasks in results.csv"
head -1 run/results.csv | grep -q '^index,scenario,seed,variant,lag,result,exit_code' ||
  fail "results.csv header: $(head -1 run/results.csv)"
grep -q '| standing | open_loop | 0.13 | 2 | 2 | 1 |' run/results.md || fail "results.md cell row"
grep -q 'largest `lag` survived at >= 95 %' run/results.md || fail "results.md threshold"
[[ $(ls run/tasks | wc -l) -eq 8 ]] || fail "not 8 task directories"
"$campaign" small.yaml --list > list.txt || fail "--list exit code"
[[ $(wc -l < list.txt) -eq 8 ]] || fail "--list: $(wc -l < list.txt) lines"
grep -q -- "--set controller.zmp_com.zmp_lag_s=0.13 --open-loop" list.txt || fail "--list command line"
# A second start has nothing to do.
"$campaign" small.yaml --out "$tmp/run" --jobs 2 > again.txt 2>&1 || fail "second start exit code"
grep -q "8 tasks, 8 done, running 0" again.txt || { cat again.txt; fail "second start ran tasks"; }

# --- spec errors: exit code 2, one line naming the file and the key
expect2() {
  local what="$1" pattern="$2"; shift 2
  "$@" > out.txt 2>&1
  local rc=$?
  [[ $rc -eq 2 ]] || { cat out.txt; fail "$what: exit code $rc, expected 2"; }
  [[ $(wc -l < out.txt) -eq 1 ]] || { cat out.txt; fail "$what: not one line"; }
  grep -q -- "$pattern" out.txt || fail "$what: message '$(cat out.txt)' lacks '$pattern'"
  ! grep -q Traceback out.txt || fail "$what: traceback"
}
bad() { sed "$1" small.yaml > bad.yaml; }
bad 's/^seeds: \[1, 2\]/seeds: [1, x]/'
expect2 "bad seed" "bad.yaml: seeds\[1\]: expected an integer" "$campaign" bad.yaml --out "$tmp/bad"
bad 's/\${lag}/${lagg}/'
expect2 "unknown reference" 'bad.yaml: grid\[lag\].set.controller.zmp_com.zmp_lag_s: ${lagg}' \
  "$campaign" bad.yaml --out "$tmp/bad"
bad 's/x: lag, series: variant}/x: nope, series: variant}/'
expect2 "plot axis" "bad.yaml: plots\[0\].x: expected one of" "$campaign" bad.yaml --out "$tmp/bad"
bad 's/^name: small/name: small\nbogus: 1/'
expect2 "unknown key" "bad.yaml: bogus: unknown key" "$campaign" bad.yaml --out "$tmp/bad"
bad "s|$standing|missing.yaml|"
expect2 "missing scenario" "bad.yaml: scenarios\[0\]: expected an existing scenario file" \
  "$campaign" bad.yaml --out "$tmp/bad"
bad 's/controller.zmp_com.zmp_lag_s/controller.zmp_com.zmp_lagg_s/'
expect2 "key softwalk-sim refuses" "(--set controller.zmp_com.zmp_lagg_s)" \
  "$campaign" bad.yaml --out "$tmp/bad"
[[ ! -e "$tmp/bad" ]] || fail "a refused spec created its --out DIR"
bad 's/^seeds: \[1, 2\]/seeds: [1, 2, 3]/'
expect2 "other spec in DIR" "holds campaign 'small' with other tasks" "$campaign" bad.yaml --out "$tmp/run"
expect2 "no --out" "expected a campaign directory" "$campaign" small.yaml
expect2 "unknown option" "unrecognized arguments" "$campaign" small.yaml --out x --bogus
expect2 "task index" "expected an index in \[0, 7\]" "$campaign" small.yaml --out "$tmp/run" --task 8

# --- killed while tasks run, then resumed: only the unfinished tasks run again
sed -e 's/^name: small/name: long/' -e 's/duration_s: 0.3/duration_s: 1.0/' \
    -e 's/^seeds: \[1, 2\]/seeds: {first: 1, count: 6}/' small.yaml > long.yaml  # 24 tasks
setsid "$campaign" long.yaml --out "$tmp/long" --jobs 2 > long1.txt 2>&1 &
pid=$!
for _ in $(seq 600); do
  [[ $(ls long/tasks/*/status.json 2>/dev/null | wc -l) -ge 4 ]] && break
  sleep 0.05
done
kill -TERM -- -"$pid"
wait "$pid"
rc=$?
[[ $rc -ne 0 ]] || fail "the killed campaign exited 0"
# Tasks ending: GNU parallel may run a task in a process group of its own, so wait for
# every task process of this campaign directory, not only the group's.
for _ in $(seq 100); do
  pgrep -g "$pid" >/dev/null || pgrep -f -- "--out $tmp/long --task" >/dev/null || break
  sleep 0.05
done
pgrep -a -g "$pid" && fail "processes of the killed campaign still run 5 s after it ended"
pgrep -a -f -- "--out $tmp/long --task" && fail "tasks of the killed campaign still run 5 s after it ended"
done1=$(ls long/tasks/*/status.json | wc -l)
[[ $done1 -ge 4 && $done1 -lt 24 ]] || fail "$done1 of 24 tasks done when killed (expected 4..23)"
! find long -name '*.tmp.*' | grep -q . || fail "temporary files left: $(find long -name '*.tmp.*')"
stat -c '%n %i %Y' long/tasks/*/status.json long/tasks/*/summary.json > before.txt
jobs1=$(grep -c -- '--task' long/joblog.txt)
"$campaign" long.yaml --out "$tmp/long" --jobs 2 > long2.txt 2>&1 || { cat long2.txt; fail "resume exit code"; }
grep -q "24 tasks, $done1 done, running $((24 - done1))" long2.txt || { cat long2.txt; fail "resume count"; }
jobs2=$(($(grep -c -- '--task' long/joblog.txt) - jobs1))
[[ $jobs2 -eq $((24 - done1)) ]] || fail "resume ran $jobs2 tasks, expected $((24 - done1))"
while read -r f inode mtime; do
  [[ "$(stat -c '%i %Y' "$f")" == "$inode $mtime" ]] || fail "$f rewritten by the resume"
done < before.txt
[[ $(ls long/tasks/*/status.json | wc -l) -eq 24 ]] || fail "not 24 tasks done after the resume"
[[ $(($(wc -l < long/results.csv) - 1)) -eq 24 ]] || fail "long/results.csv rows"

# --- the Slurm script by hand for two array ids: the same summaries as the local run
"$campaign" small.yaml --out "$tmp/slurm" --slurm > slurm.txt 2>&1 || { cat slurm.txt; fail "--slurm exit code"; }
grep -q '^#SBATCH --array=0-7%8$' slurm/slurm.sh || fail "slurm.sh: no --array=0-7%8"
grep -q -- '--task "$SLURM_ARRAY_TASK_ID"' slurm/slurm.sh || fail "slurm.sh: no --task"
for id in 1 6; do
  SLURM_ARRAY_TASK_ID=$id bash slurm/slurm.sh || fail "slurm.sh for id $id"
done
strip() {  # a summary without its wall-clock keys
  "$py" -c 'import json, sys
d = json.load(open(sys.argv[1]))
print(json.dumps({k: v for k, v in d.items() if k not in ("wall_time_s", "realtime_factor",
      "physics_wall_time_s") and not k.startswith("tick_time_")}, sort_keys=True))' "$1"
}
for id in 00001 00006; do
  [[ -s slurm/tasks/$id/summary.json ]] || fail "slurm/tasks/$id/summary.json missing"
  [[ "$(strip slurm/tasks/$id/summary.json)" == "$(strip run/tasks/$id/summary.json)" ]] ||
    fail "task $id: the Slurm summary differs from the local one"
done
"$campaign" small.yaml --out "$tmp/slurm" --aggregate-only > agg.txt 2>&1
rc=$?
[[ $rc -eq 1 ]] || { cat agg.txt; fail "--aggregate-only with 6 tasks missing: exit code $rc, expected 1"; }
[[ $(($(wc -l < slurm/results.csv) - 1)) -eq 8 ]] || fail "slurm/results.csv rows"
[[ $(cut -d, -f6 slurm/results.csv | grep -c '^completed$') -eq 2 ]] || fail "slurm/results.csv: not 2 completed"
[[ $(cut -d, -f6 slurm/results.csv | grep -c '^missing$') -eq 6 ]] || fail "slurm/results.csv: not 6 missing"
echo "ok: 8 tasks run, spec errors refused, killed with $done1 of 24 done and resumed with" \
     "$jobs2 run, Slurm ids 1 and 6 identical to the local run"
