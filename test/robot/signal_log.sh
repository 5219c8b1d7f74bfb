#!/usr/bin/env bash
# softwalk-robot with telemetry.log, stopped by SIG (INT or TERM) while it runs: the stop
# sequence runs (exit 0, "stopped by SIG..."), and the log reads back whole with
# softwalk-log-export, one record per tick on every channel up to the last held tick.
# Usage: signal_log.sh ROBOT EXPORT CONFIG_DIR SIG
set -u
robot="$1"; export_tool="$2"; config="$3"; sig="$4"
tmp=$(mktemp -d); trap 'kill -KILL "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
printf '%s\n' "scenario: $config/scenarios/standing.yaml" "hal: {kind: mujoco}" "duration_s: 0" \
  "stop: {hold_ticks: 50}" "progress_period_s: 0" "telemetry: {log: $tmp/run.lcmlog}" > "$tmp/r.yaml"
"$robot" --config "$tmp/r.yaml" 2> "$tmp/err.txt" &
pid=$!
for _ in $(seq 600); do
  grep -q "^softwalk-robot: standing on mujoco" "$tmp/err.txt" && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
grep -q "^softwalk-robot: standing on mujoco" "$tmp/err.txt" || { echo "FAIL: no start line"; cat "$tmp/err.txt"; exit 1; }
sleep 1
kill -"$sig" "$pid"
for _ in $(seq 600); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
wait "$pid"; rc=$?
cat "$tmp/err.txt"
[[ $rc -eq 0 ]] || { echo "FAIL: exit code $rc"; exit 1; }
final=$(grep "^softwalk-robot: stopped by SIG$sig after" "$tmp/err.txt")
[[ -n "$final" ]] || { echo "FAIL: not stopped by SIG$sig"; exit 1; }
ticks=$(sed -E 's/.* after ([0-9]+) ticks.*/\1/' <<<"$final")
"$export_tool" "$tmp/run.lcmlog" --csv "$tmp/csv" > "$tmp/export.txt" 2>&1 || { echo "FAIL: log export"; cat "$tmp/export.txt"; exit 1; }
grep -q "damaged" "$tmp/export.txt" && { echo "FAIL: damaged log"; cat "$tmp/export.txt"; exit 1; }
for ch in robot_state command_applied controller_status; do
  rows=$(($(wc -l < "$tmp/csv/$ch.csv") - 1))
  [[ $rows -eq $ticks ]] || { echo "FAIL: $ch.csv has $rows rows, the runner reports $ticks ticks"; exit 1; }
done
echo "ok: SIG$sig: $ticks ticks, every one in the log, which reads back whole"
