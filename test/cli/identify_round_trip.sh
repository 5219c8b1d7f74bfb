#!/usr/bin/env bash
# Walk, log, identify, walk again: softwalk-identify's YAML is taken as is by a scenario
# (controller: {identified: FILE}) and the paper's gravel walk completes with it.
# Usage: identify_round_trip.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
identify="$(dirname "$sim")/../tools/identify/softwalk-identify"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$sim" --scenario "$config/scenarios/identify.yaml" --seed 4 --log "$tmp/excite.lcmlog" --quiet \
  --summary "$tmp/excite.json" >/dev/null 2>&1
"$identify" --log "$tmp/excite.lcmlog" --out "$tmp/identified.yaml" >/dev/null 2>"$tmp/identify.err"
rc=$?
[[ $rc -le 1 && -s "$tmp/identified.yaml" ]] || { echo "FAIL: identify exit $rc"; cat "$tmp/identify.err"; exit 1; }
grep -q "vertical_N_per_m" "$tmp/identified.yaml" || { echo "FAIL: no stiffness identified"; cat "$tmp/identified.yaml"; exit 1; }
sed -e "s|^robot: .*|robot: $config/robots/hrp4/robot.yaml|" \
    -e "s|sizes_for_robot: \.\./robots|sizes_for_robot: $config/robots|" \
    -e "s|^controller:|controller:\n  identified: $tmp/identified.yaml|" \
    -e "/zmp_lag_s:/d" "$config/scenarios/paper_gravel.yaml" > "$tmp/again.yaml"
"$sim" --scenario "$tmp/again.yaml" --seed 4 --quiet --summary "$tmp/again.json"; rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: the walk with identified values exit $rc"; cat "$tmp/again.json"; exit 1; }
echo "ok: identified"; grep -A3 -E "^(zmp_lag|sole_stiffness):" "$tmp/identified.yaml" | head -12
