#!/usr/bin/env bash
# The deployment path end to end in two processes: softwalk-robot (the controller, real-time
# paced, hal.kind lcm) and softwalk-sim --bridge (the simulated HRP-4 as the bridge's
# hardware, on its own clock as hardware is) over tcpq, inside a network namespace with only
# loopback. The robot stands on gravel for 4 s with no safety event and no command refused;
# SIGINT during a second run stops the runner in damped hold, which the bridge applies.
# With a fourth argument "walk" it runs the paper's gravel walk instead (21 s of real time,
# not in CI: a stall of a process for more than the tolerances below, which a shared
# virtual machine has now and then, fails it; docs/results.md).
# The fifth argument is the runner's pacing.mode: free_running (the default; with freshness
# tolerances of 0.5 s, see run()) or state_triggered (each tick released by the bridge's
# state; with the default tolerances of 15 ms, the bridge's watchdog included).
# SOFTWALK_TOLERANCES=default or relaxed overrides that choice of tolerances.
# Usage: sim_robot_tcpq.sh SIM ROBOT CONFIG_DIR [stand|walk] [free_running|state_triggered].
# Exit 77 (skip) without a namespace or relay.
set -u
sim="$1"; robot="$2"; config="$3"; mode="${4:-stand}"; pacing="${5:-free_running}"
case "$pacing" in
  free_running) tolerances="${SOFTWALK_TOLERANCES:-relaxed}" ;;
  state_triggered) tolerances="${SOFTWALK_TOLERANCES:-default}" ;;
  *) echo "usage: $0 SIM ROBOT CONFIG_DIR [stand|walk] [free_running|state_triggered]"; exit 2 ;;
esac
[[ $tolerances == default || $tolerances == relaxed ]] || { echo "SOFTWALK_TOLERANCES: default or relaxed"; exit 2; }
port=7701
url="tcpq://127.0.0.1:$port"
jar=/usr/share/java/lcm.jar

if [[ "${SOFTWALK_IN_NETNS:-}" != 1 ]]; then
  command -v unshare >/dev/null || { echo "SKIP: unshare(1) not found (util-linux)"; exit 77; }
  if ! out=$(unshare -n true 2>&1); then
    echo "SKIP: unshare -n not permitted here ($out); needs root or user namespaces"; exit 77
  fi
  SOFTWALK_IN_NETNS=1 exec unshare -n bash "$0" "$@"
fi
command -v java >/dev/null && [[ -f $jar ]] || { echo "SKIP: no java or $jar (the tcpq relay)"; exit 77; }
ip link set lo up || { echo "SKIP: cannot bring up loopback in the namespace"; exit 77; }

tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
py=/usr/bin/python3

# The relay stands for the network between the control PC and the robot, which on the robot
# is the kernel's and no process's: real-time where permitted, like the two sides. At the
# normal priority, on a machine busy with a build, it alone delayed states by 5-15 ms now
# and then (state-triggered, standing 4 s: 5-39 missed states; real-time: 0-1).
relay_rt=()
chrt -f 20 true 2>/dev/null && relay_rt=(chrt -f 20)
"${relay_rt[@]}" java -cp "$jar" lcm.lcm.TCPService "$port" >"$tmp/relay.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break; sleep 0.1; done
(exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null || { echo "FAIL: the relay does not listen"; cat "$tmp/relay.log"; exit 1; }

run() {  # run NAME SCENARIO DURATION [SIGNAL_AFTER_S]
  local name="$1" scenario="$2" duration="$3" signal_after="${4:-}"
  # relaxed: freshness tolerances of 0.5 s instead of 15 ms (and the bridge's watchdog
  # likewise): free-running on shared virtual machines that stall a process for tens of
  # milliseconds now and then, this test must not fail for the machine's timing; a
  # dedicated control PC keeps the defaults (docs/results.md has runs with both).
  local hal_tol="" safety=() watchdog=()
  if [[ $tolerances == relaxed ]]; then
    hal_tol=", stale_ticks: 100, echo_lag_tolerance: 100"
    safety=("safety: {joint_stale_ticks: 100, state_stale_ticks: 100, max_stamp_gap_periods: 100}")
    watchdog=(--bridge-watchdog-periods 100)
  fi
  printf '%s\n' "scenario: $scenario" "hal: {kind: lcm, url: \"$url\"$hal_tol}" "pacing: {mode: $pacing}" \
    "realtime: {lock_memory: true, fifo_priority: 40, required: false}" "duration_s: $duration" \
    "${safety[@]}" "stop: {hold_ticks: 100}" "progress_period_s: 0" > "$tmp/$name.yaml"
  # The bridge stands for the robot's hardware process: real-time too where permitted (a
  # 15 ms stall of either side is a stale state, and the runner stops in damped hold).
  local rt=()
  chrt -f 30 true 2>/dev/null && rt=(chrt -f 30)
  "${rt[@]}" "$sim" --scenario "$scenario" --bridge "$url" "${watchdog[@]}" \
    --summary "$tmp/$name.bridge.json" >"$tmp/$name.bridge.log" 2>&1 &
  local bridge=$!
  pids+=("$bridge")
  sleep 0.5  # the bridge subscribes before the host's first request (the host also resends)
  if [[ -n $signal_after ]]; then
    "$robot" --config "$tmp/$name.yaml" >"$tmp/$name.robot.log" 2>&1 &
    local host=$!
    sleep "$signal_after"; kill -INT "$host"; wait "$host"; host_rc=$?
  else
    "$robot" --config "$tmp/$name.yaml" >"$tmp/$name.robot.log" 2>&1; host_rc=$?
  fi
  wait "$bridge"; bridge_rc=$?
  cat "$tmp/$name.robot.log" "$tmp/$name.bridge.log"
}

if [[ $mode == walk ]]; then
  run walk "$config/scenarios/paper_gravel.yaml" 21; seconds=21
  grep -q "(walk finished)" "$tmp/walk.robot.log" || { echo "FAIL: the walk did not finish"; exit 1; }
else
  # paper_gravel.yaml standing: the gravel bed and the soft soles, no walk.
  sed -e 's/^name: paper_gravel/name: gravel_standing/' -e 's/^  kind: walk/  kind: stand/' \
    -e 's|^robot: ../robots|robot: '"$config"'/robots|' "$config/scenarios/paper_gravel.yaml" |
    grep -v -e '^walk:' -e '^  steps:' -e '^  step_length_m:' -e '^  step_width_m:' -e '^  sizes_for_robot:' -e '^  ssp_s:' \
      -e '^  dsp_s:' -e '^  first_foot:' -e '^  swing_height_m:' -e '^  stand_before_walk_s:' > "$tmp/gravel_standing.yaml"
  run walk "$tmp/gravel_standing.yaml" 4; seconds=4
fi
[[ $host_rc -eq 0 && $bridge_rc -eq 0 ]] || { echo "FAIL: $mode: robot exit $host_rc, bridge exit $bridge_rc"; exit 1; }
$py - "$tmp/walk.bridge.json" "$seconds" "$pacing" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
b = s["lcm_bridge"]
bad = []
if s["fell"] or not s["host_came_and_went"]: bad.append("fell or no host")
if s["max_tilt_deg"] > 5: bad.append("tilt %.1f deg" % s["max_tilt_deg"])
if b["commands_rejected"] or b["watchdog_trips"]: bad.append("rejected %d, watchdog %d" % (b["commands_rejected"], b["watchdog_trips"]))
# The bridge runs on its own clock: it steps every period, with the newest command or the
# last one again. Two free-running 200 Hz loops drift in phase, so some periods see two
# commands (the older is superseded) and the next none; most periods still have a new one.
# Triggered by the bridge's states, the runner answers each within the period: nearly all.
periods = b["commands_applied"] + b["commands_repeated"]
share = 0.8 if sys.argv[3] == "state_triggered" else 0.4
if periods < float(sys.argv[2]) * 200 * 0.8: bad.append("only %d periods stepped" % periods)
if b["commands_applied"] < share * periods: bad.append("only %d of %d periods had a new command" % (b["commands_applied"], periods))
if bad: print("FAIL: bridge:", "; ".join(bad)); print(json.dumps(s, indent=1)); sys.exit(1)
print("ok: bridge applied %d commands in %d periods, %.1f s simulated, max tilt %.2f deg" % (b["commands_applied"], periods, s["sim_time_s"], s["max_tilt_deg"]))
PY

run stop "$config/scenarios/standing.yaml" 0 3
[[ $host_rc -eq 0 && $bridge_rc -eq 0 ]] || { echo "FAIL: SIGINT stop: robot exit $host_rc, bridge exit $bridge_rc"; exit 1; }
grep -q "stopped by SIGINT" "$tmp/stop.robot.log" && grep -q "safe state damped_hold (applied damped_hold)" "$tmp/stop.robot.log" ||
  { echo "FAIL: SIGINT did not end in damped hold"; exit 1; }
# The bridge dies mid-run (SIGKILL): the runner sees the silence as the link's failure,
# holds (damped hold, never servos off however long it lasts) and exits 1 naming it.
printf '%s\n' "scenario: $config/scenarios/standing.yaml" \
  "hal: {kind: lcm, url: \"$url\", stale_ticks: 20, echo_lag_tolerance: 20}" "pacing: {mode: $pacing}" "duration_s: 3" \
  "safety: {joint_stale_ticks: 20, state_stale_ticks: 20, max_stamp_gap_periods: 20}" \
  "stop: {hold_ticks: 100}" "progress_period_s: 0" > "$tmp/dies.yaml"
"$sim" --scenario "$config/scenarios/standing.yaml" --bridge "$url" --quiet >"$tmp/dies.bridge.log" 2>&1 &
bridge=$!
sleep 0.5
timeout 60 "$robot" --config "$tmp/dies.yaml" >"$tmp/dies.robot.log" 2>&1 &
host=$!
sleep 1.5; kill -9 "$bridge"; wait "$bridge" 2>/dev/null
wait "$host"; host_rc=$?
cat "$tmp/dies.robot.log"
[[ $host_rc -eq 1 ]] || { echo "FAIL: bridge killed: runner exit $host_rc, expected 1"; exit 1; }
grep -qE "FAILED: safety filter tripped: first event (link_errors|joint_stale|state_stale)" "$tmp/dies.robot.log" ||
  { echo "FAIL: the runner did not name the link"; exit 1; }
grep -q "servo_off" "$tmp/dies.robot.log" && { echo "FAIL: servos switched off for a dead link"; exit 1; }
echo "ok: $mode on gravel over $url in two processes ($pacing, $tolerances tolerances); SIGINT stops in damped hold; a dead bridge is held"
