#!/usr/bin/env bash
# softwalk-robot's telemetry: telemetry.log writes softwalk-sim's channels from the
# publisher thread; the log reads back intact (softwalk-log-export validates every event)
# with one record per tick, the stop's hold included, and none dropped. A malformed
# telemetry URL is a configuration error. Usage: telemetry_log.sh ROBOT EXPORT CONFIG_DIR
set -u
robot="$1"; export_tool="$2"; config="$3"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
printf '%s\n' "scenario: $config/scenarios/standing.yaml" "hal: {kind: mujoco}" "duration_s: 2" \
  "stop: {hold_ticks: 50}" "progress_period_s: 0" "telemetry: {log: $tmp/run.lcmlog}" > "$tmp/r.yaml"
out=$(timeout 60 "$robot" --config "$tmp/r.yaml" 2>&1); rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: runner exit $rc: $out"; exit 1; }
grep -q "telemetry $tmp/run.lcmlog: 450 ticks, 0 dropped" <<<"$out" || { echo "FAIL: telemetry line: $out"; exit 1; }
"$export_tool" "$tmp/run.lcmlog" --csv "$tmp/csv" --quiet || { echo "FAIL: the runner's log does not read back"; exit 1; }
for ch in robot_state command_desired command_applied stabilizer controller_status loop_timing sim_truth; do
  rows=$(($(wc -l < "$tmp/csv/$ch.csv") - 1))
  [[ $rows -eq 450 ]] || { echo "FAIL: $ch.csv has $rows rows, expected 450 (400 ticks + 50 held)"; exit 1; }
done
grep -q "^simulated: true" "$tmp/csv/metadata.txt" || { echo "FAIL: metadata does not say simulated"; exit 1; }
printf '%s\n' "scenario: $config/scenarios/standing.yaml" "hal: {kind: mujoco}" "telemetry: {lcm_url: nowhere}" > "$tmp/bad.yaml"
out=$("$robot" --config "$tmp/bad.yaml" 2>&1); rc=$?
[[ $rc -eq 2 && $out == *"bad.yaml:3: telemetry.lcm_url: expected an LCM URL"* ]] || { echo "FAIL: bad URL: exit $rc: $out"; exit 1; }
echo "ok: the runner's log reads back, 450 ticks on every channel"
