#!/usr/bin/env bash
# softwalk-robot: --help works; bad usage and each kind of bad runner config exit with code 2
# and one line "file:line: key: expected ...". Usage: usage_errors.sh ROBOT CONFIG_DIR
set -u
robot="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
failures=0

expect() {  # expect CODE PATTERN -- ARGS...
  local code="$1" pattern="$2"; shift 3
  local out rc
  out=$(timeout 60 "$robot" "$@" 2>&1); rc=$?
  if [[ $rc -ne $code ]]; then
    echo "FAIL: '$*' exited $rc, expected $code. Output: $out"; failures=$((failures + 1)); return
  fi
  if ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL: '$*' output lacks /$pattern/: $out"; failures=$((failures + 1)); return
  fi
  if [[ $code -eq 2 && "${2:-}" == *.yaml && $(grep -c . <<<"$out") -ne 1 ]]; then
    echo "FAIL: '$*' printed more than one line: $out"; failures=$((failures + 1)); return
  fi
  echo "ok: $* -> $rc: $(head -1 <<<"$out")"
}

scenario="$config/scenarios/standing.yaml"
cfg() {  # cfg NAME LINES...: a runner config in $tmp
  local name="$1"; shift
  printf '%s\n' "$@" > "$tmp/$name.yaml"
  echo "$tmp/$name.yaml"
}
ok_hal='hal: {kind: mujoco}'
cfg malformed "scenario: $scenario" 'hal: [mujoco' >/dev/null
cfg no_hal "scenario: $scenario" 'duration_s: 1' >/dev/null
cfg no_kind "scenario: $scenario" 'hal:' '  seed: 1' >/dev/null
cfg bad_kind "scenario: $scenario" 'hal:' '  kind: ethercat' >/dev/null
cfg lcm "scenario: $scenario" 'hal:' '  kind: lcm' >/dev/null
cfg can "scenario: $scenario" 'hal:' '  kind: can' >/dev/null
cfg hal_key "scenario: $scenario" 'hal:' '  kind: mujoco' '  seeed: 1' >/dev/null
cfg rt_key "scenario: $scenario" "$ok_hal" 'realtime:' '  priority: 80' >/dev/null
cfg rt_range "scenario: $scenario" "$ok_hal" 'realtime:' '  fifo_priority: 120' >/dev/null
cfg rt_type "scenario: $scenario" "$ok_hal" 'realtime:' '  lock_memory: maybe' >/dev/null
cfg cpu_range "scenario: $scenario" "$ok_hal" 'realtime: {cpu: -2}' >/dev/null
cfg hold "scenario: $scenario" "$ok_hal" 'stop:' '  hold_ticks: 0' >/dev/null
cfg duration "scenario: $scenario" "$ok_hal" 'duration_s: soon' >/dev/null
cfg top_key "scenario: $scenario" "$ok_hal" 'durations: 1' >/dev/null
cfg no_scenario "scenario: nowhere.yaml" "$ok_hal" >/dev/null
cfg bad_scenario "scenario: broken_scenario.yaml" "$ok_hal" >/dev/null
printf 'name: t\nrobot: %s\nduration_s: forever\n' "$config/robots/hrp4/robot.yaml" > "$tmp/broken_scenario.yaml"

expect 0 "Usage|--config" -- --help
expect 2 "--config is required" --
expect 2 "unrecognized|The following argument" -- --config x --no-such-flag
expect 2 "$tmp/missing.yaml: cannot open file" -- --config "$tmp/missing.yaml"
expect 2 "$tmp/malformed.yaml:[0-9]+: malformed YAML" -- --config "$tmp/malformed.yaml"
expect 2 "$tmp/no_hal.yaml:1: hal: missing required key" -- --config "$tmp/no_hal.yaml"
expect 2 "$tmp/no_kind.yaml:3: hal.kind: missing required key" -- --config "$tmp/no_kind.yaml"
expect 2 "$tmp/bad_kind.yaml:3: hal.kind: expected one of mujoco, lcm, can, got \"ethercat\"" -- --config "$tmp/bad_kind.yaml"
# The CAN backend opens the control PC's interfaces: here there are none (no PF_CAN in this
# kernel, or no can0), and configure says so.
expect 1 "HAL configure: can0: (this kernel has no SocketCAN|no such CAN interface)" -- --config "$tmp/can.yaml"
cfg can_bad_map "scenario: $scenario" 'hal:' '  kind: can' '  bus_map: nowhere.yaml' >/dev/null
expect 2 "$tmp/can_bad_map.yaml:4: hal.bus_map: expected an existing bus map YAML" -- --config "$tmp/can_bad_map.yaml"
expect 2 "$tmp/lcm.yaml:3: hal.url: missing required key" -- --config "$tmp/lcm.yaml"
cfg lcm_url "scenario: $scenario" 'hal:' '  kind: lcm' '  url: nowhere' >/dev/null
expect 2 "$tmp/lcm_url.yaml:4: hal.url: expected an LCM URL such as tcpq://127.0.0.1:7700" -- --config "$tmp/lcm_url.yaml"
expect 2 "$tmp/hal_key.yaml:4: hal.seeed: unknown key \(expected one of: kind, seed\)" -- --config "$tmp/hal_key.yaml"
expect 2 "$tmp/rt_key.yaml:4: realtime.priority: unknown key" -- --config "$tmp/rt_key.yaml"
expect 2 "$tmp/rt_range.yaml:4: realtime.fifo_priority: expected an integer in \[0, 99\], got \"120\"" -- --config "$tmp/rt_range.yaml"
expect 2 "$tmp/rt_type.yaml:4: realtime.lock_memory: expected true or false, got \"maybe\"" -- --config "$tmp/rt_type.yaml"
expect 2 "$tmp/cpu_range.yaml:3: realtime.cpu: expected an integer in \[-1, " -- --config "$tmp/cpu_range.yaml"
expect 2 "$tmp/hold.yaml:4: stop.hold_ticks: expected an integer in \[1, " -- --config "$tmp/hold.yaml"
expect 2 "$tmp/duration.yaml:3: duration_s: expected a number in \[0, " -- --config "$tmp/duration.yaml"
expect 2 "$tmp/top_key.yaml:3: durations: unknown key" -- --config "$tmp/top_key.yaml"
expect 2 "$tmp/no_scenario.yaml:1: scenario: expected an existing scenario YAML" -- --config "$tmp/no_scenario.yaml"
expect 2 "$tmp/broken_scenario.yaml:3: duration_s: expected a number" -- --config "$tmp/bad_scenario.yaml"

# pacing: the mode's values, state_triggered only over LCM, the deadline's range and mode.
lcm_hal='hal: {kind: lcm, url: "tcpq://127.0.0.1:7700"}'
cfg pacing_mujoco "scenario: $scenario" "$ok_hal" 'pacing:' '  mode: state_triggered' >/dev/null
cfg pacing_mode "scenario: $scenario" "$lcm_hal" 'pacing:' '  mode: triggered' >/dev/null
cfg pacing_scalar "scenario: $scenario" "$lcm_hal" 'pacing: state_triggered' >/dev/null
cfg pacing_deadline "scenario: $scenario" "$lcm_hal" 'pacing:' '  mode: state_triggered' '  state_deadline_periods: 1' >/dev/null
cfg pacing_deadline_type "scenario: $scenario" "$lcm_hal" 'pacing: {mode: state_triggered, state_deadline_periods: soon}' >/dev/null
cfg pacing_free_deadline "scenario: $scenario" "$lcm_hal" 'pacing:' '  state_deadline_periods: 2' >/dev/null
cfg pacing_key "scenario: $scenario" "$lcm_hal" 'pacing:' '  mode: state_triggered' '  deadline_s: 0.01' >/dev/null
expect 2 "$tmp/pacing_mujoco.yaml:4: pacing.mode: expected free_running with hal.kind mujoco \(state_triggered needs hal.kind lcm" -- --config "$tmp/pacing_mujoco.yaml"
expect 2 "$tmp/pacing_mode.yaml:4: pacing.mode: expected one of free_running, state_triggered, got \"triggered\"" -- --config "$tmp/pacing_mode.yaml"
expect 2 "$tmp/pacing_scalar.yaml:3: pacing: expected a mapping" -- --config "$tmp/pacing_scalar.yaml"
expect 2 "$tmp/pacing_deadline.yaml:5: pacing.state_deadline_periods: expected a number in \[1.1, 100\], got \"1\"" -- --config "$tmp/pacing_deadline.yaml"
expect 2 "$tmp/pacing_deadline_type.yaml:3: pacing.state_deadline_periods: expected a number" -- --config "$tmp/pacing_deadline_type.yaml"
expect 2 "$tmp/pacing_free_deadline.yaml:4: pacing.state_deadline_periods: expected mode: state_triggered beside it" -- --config "$tmp/pacing_free_deadline.yaml"
expect 2 "$tmp/pacing_key.yaml:5: pacing.deadline_s: unknown key \(expected one of: mode, state_deadline_periods\)" -- --config "$tmp/pacing_key.yaml"

[[ -e MUJOCO_LOG.TXT ]] && { echo "FAIL: MUJOCO_LOG.TXT written"; failures=$((failures + 1)); }
[[ $failures -eq 0 ]] || exit 1
