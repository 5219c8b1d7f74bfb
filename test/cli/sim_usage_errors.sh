#!/usr/bin/env bash
# softwalk-sim: --help works; bad usage and each kind of bad configuration exit with code 2
# and one message line naming the file and the key. Usage: sim_usage_errors.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
failures=0

expect() {  # expect CODE PATTERN -- ARGS...
  local code="$1" pattern="$2"; shift 3
  local out rc
  out=$("$sim" "$@" 2>&1); rc=$?
  if [[ $rc -ne $code ]]; then
    echo "FAIL: '$*' exited $rc, expected $code. Output: $out"; failures=$((failures + 1)); return
  fi
  if ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL: '$*' output lacks /$pattern/: $out"; failures=$((failures + 1)); return
  fi
  echo "ok: $* -> $rc"
}

robot="$config/robots/hrp4/robot.yaml"
printf 'name: t\nrobot: %s\nduration_s: 1\ntiming: {control_period: 0.005}\n' "$robot" > "$tmp/unknown.yaml"
printf 'name: t\nrobot: %s\nduration_s: long\n' "$robot" > "$tmp/type.yaml"
printf 'name: t\nrobot: %s\nduration_s: 1e9\n' "$robot" > "$tmp/range.yaml"
printf 'name: t\nrobot: [%s\n' "$robot" > "$tmp/malformed.yaml"
printf 'name: t\nrobot: %s\nduration_s: 1\nsoles:\n  kind: soft\n  pads_x: 4\n' "$robot" > "$tmp/pads.yaml"
printf 'name: t\nrobot: %s\nduration_s: 1\nsoles:\n  kind: soft\n  layout: corners_centre\n  pads_y: 3\n' "$robot" > "$tmp/fixed_pads.yaml"
printf 'name: t\nrobot: %s\nduration_s: 1\ntiming: {physics_step_s: 0.005}\nsoles: {kind: soft}\n' "$robot" > "$tmp/step.yaml"

expect 0 "Usage|--scenario" -- --help
expect 2 "unrecognized|The following argument" -- --no-such-flag
expect 2 "seed" -- --seed minus-one
expect 2 "$tmp/missing.yaml: cannot open file" -- --scenario "$tmp/missing.yaml"
expect 2 "$tmp/malformed.yaml:[0-9]+: malformed YAML" -- --scenario "$tmp/malformed.yaml"
expect 2 "$tmp/unknown.yaml:4: timing.control_period: unknown key" -- --scenario "$tmp/unknown.yaml"
expect 2 "duration_s: expected a number in \[0, 3600\], got \"long\"" -- --scenario "$tmp/type.yaml"
expect 2 "duration_s: expected a number in \[0, 3600\], got \"1e9\"" -- --scenario "$tmp/range.yaml"
expect 2 "$tmp/pads.yaml:[0-9]+: soles.pads_x: expected an odd count" -- --scenario "$tmp/pads.yaml"
expect 2 "$tmp/fixed_pads.yaml:[0-9]+: soles.pads_y: expected no pad count with layout: corners_centre" -- --scenario "$tmp/fixed_pads.yaml"
expect 2 "Euler unstable at a 0.005 s step" -- --scenario "$tmp/step.yaml"
# --set: errors name the override; pushes and plant links are checked by name.
standing="$config/scenarios/standing.yaml"
expect 2 "\(--set duration_s\): duration_s: expected a number" -- --scenario "$standing" --set duration_s=soon
expect 2 "\(--set walk.ssp_s\): walk: unknown key" -- --scenario "$standing" --set walk.ssp_s=0.7
expect 2 "expected key.path=value" -- --scenario "$standing" --set no_value
expect 2 "disturbances.pushes\[0\].body: no link named \"nope\"" -- --scenario "$standing" \
  --set 'disturbances.pushes=[{at_s: 1, impulse_Ns: [5, 0, 0], body: nope}]'
expect 2 "plant.com_offset_m: no link named \"nope\"" -- --scenario "$standing" --set 'plant.com_offset_m={nope: [0, 0, 0]}'
expect 2 "not with --bridge" -- --scenario "$standing" --bridge tcpq://127.0.0.1:7799 \
  --set 'disturbances.pushes=[{at_s: 1, impulse_Ns: [5, 0, 0]}]'

# Nothing was written by a rejected run.
[[ -e MUJOCO_LOG.TXT ]] && { echo "FAIL: MUJOCO_LOG.TXT written"; failures=$((failures + 1)); }
[[ $failures -eq 0 ]] || exit 1
