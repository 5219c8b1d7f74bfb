#!/usr/bin/env bash
# softwalk-sim --log --summary, SIG (INT or TERM) mid-walk: the episode ends at the next
# tick, the exit code is 128 + the signal's number, the summary says "interrupted" by it,
# and the log reads back whole with softwalk-log-export.
# Usage: signal_log.sh SIM LOG_EXPORT CONFIG_DIR SIG
set -u
sim="$1"; export_tool="$2"; config="$3"; sig="$4"
tmp=$(mktemp -d); trap 'kill -KILL "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
"$sim" --scenario "$config/scenarios/paper_gravel.yaml" --set duration_s=600 \
  --log "$tmp/walk.lcmlog" --summary "$tmp/summary.json" 2> "$tmp/err.txt" &
pid=$!
# The first progress line comes after the model is built and a tenth of the run is done.
for _ in $(seq 600); do
  grep -q " t = " "$tmp/err.txt" && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
grep -q " t = " "$tmp/err.txt" || { echo "FAIL: no progress line"; cat "$tmp/err.txt"; exit 1; }
kill -"$sig" "$pid"
wait "$pid"; rc=$?
cat "$tmp/err.txt"
want=$((128 + $(kill -l "$sig")))
[[ $rc -eq $want ]] || { echo "FAIL: exit code $rc, expected $want"; exit 1; }
grep -q '"interrupted": true' "$tmp/summary.json" || { echo "FAIL: summary not interrupted"; cat "$tmp/summary.json"; exit 1; }
grep -q "\"interrupted_by\": \"SIG$sig\"" "$tmp/summary.json" || { echo "FAIL: interrupted_by"; exit 1; }
grep -q '"completed": false' "$tmp/summary.json" || { echo "FAIL: an interrupted run counted as completed"; exit 1; }
"$export_tool" "$tmp/walk.lcmlog" --csv "$tmp/csv" > "$tmp/export.txt" 2>&1 || { echo "FAIL: log export"; cat "$tmp/export.txt"; exit 1; }
cat "$tmp/export.txt"
grep -q "damaged" "$tmp/export.txt" && { echo "FAIL: damaged log"; exit 1; }
# The log ends where the run did: its last simulated time is the summary's sim_time_s (one
# tick of slack), and far short of the 600 s asked for.
sim_s=$(sed -nE 's/.*"sim_time_s": ([0-9.e+-]+).*/\1/p' "$tmp/summary.json")
last_us=$(tail -n 1 "$tmp/csv/stabilizer.csv" | cut -d, -f2)
awk -v s="$sim_s" -v u="$last_us" 'BEGIN { exit !(s > 1 && s < 590 && (u / 1e6 - s) < 0.011 && (s - u / 1e6) < 0.011) }' ||
  { echo "FAIL: summary sim_time_s $sim_s, last logged tick at $last_us us"; exit 1; }
echo "ok: SIG$sig after $sim_s s simulated: exit $rc, summary interrupted, log whole"
