#!/usr/bin/env bash
# The standing scenario completes without a fall and writes the summary keys that later
# features extend. Usage: standing_scenario.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
"$sim" --scenario "$config/scenarios/standing.yaml" --seed 3 --summary summary.json --quiet
rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: exit code $rc"; cat summary.json; exit 1; }
for key in scenario seed fell completed sim_time_s wall_time_s realtime_factor; do
  grep -q "\"$key\":" summary.json || { echo "FAIL: summary lacks $key"; cat summary.json; exit 1; }
done
grep -q '"fell": false' summary.json || { echo "FAIL: fell"; cat summary.json; exit 1; }
grep -q '"completed": true' summary.json || { echo "FAIL: not completed"; cat summary.json; exit 1; }
grep -q '"seed": 3' summary.json || { echo "FAIL: seed not recorded"; exit 1; }
grep -qE '"sim_time_s": 10(\.0+)?,' summary.json || { echo "FAIL: sim time"; cat summary.json; exit 1; }
[[ -e MUJOCO_LOG.TXT ]] && { echo "FAIL: MUJOCO_LOG.TXT written in the working directory"; exit 1; }
echo "ok: standing completed"; cat summary.json
