#!/usr/bin/env bash
# Every robot in config/robots/ stands for 5 s (standing.yaml, rigid soles) and walks 4
# steps on flat ground with soft soles (paper_flat.yaml), each from its own robot.yaml.
# Usage: robots_smoke.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
n=0
for robot in "$config"/robots/*/robot.yaml; do
  name=$(basename "$(dirname "$robot")")
  "$sim" --scenario "$config/scenarios/standing.yaml" --set "robot=$robot" --set duration_s=5 --seed 1 \
    --quiet --summary "$tmp/$name.stand.json" || { echo "FAIL: $name does not stand 5 s (exit $?)"; cat "$tmp/$name.stand.json"; exit 1; }
  "$sim" --scenario "$config/scenarios/paper_flat.yaml" --set "robot=$robot" --set walk.steps=4 --seed 1 \
    --quiet --summary "$tmp/$name.walk.json" || { echo "FAIL: $name does not walk 4 steps on flat (exit $?)"; cat "$tmp/$name.walk.json"; exit 1; }
  python3 - "$tmp/$name.walk.json" "$name" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
assert s["completed"] and s["steps_completed"] == 4, (sys.argv[2], s["completed"], s["steps_completed"])
print(f"ok: {sys.argv[2]} stands and walks 4 steps on flat, COM error {s['com_error_rms_m']:.4f} m")
PY
  n=$((n + 1))
done
[[ $n -ge 1 ]] || { echo "FAIL: no robot.yaml under $config/robots"; exit 1; }
echo "ok: $n robot(s)"
