#!/usr/bin/env bash
# softwalk-robot with the shipped desk-test config (MuJoCo, standing): SIG (INT or TERM)
# after about 2 s of real-time running gives a clean stop: exit 0, the final line reports
# the damped-hold safe state actually applied, and the simulated robot is still standing.
# Usage: signal_stop.sh ROBOT CONFIG_DIR SIG
set -u
robot="$1"; config="$2"; sig="$3"
tmp=$(mktemp -d); trap 'kill -KILL "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
cd "$tmp"
"$robot" --config "$config/runner/hrp4_sim.yaml" 2> err.txt &
pid=$!
# Model loading and the MuJoCo compile come first: wait for the start line, not a guess.
for _ in $(seq 600); do
  grep -q "^softwalk-robot: standing on mujoco" err.txt && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
grep -q "^softwalk-robot: standing on mujoco" err.txt || { echo "FAIL: no start line"; cat err.txt; exit 1; }
sleep 2
kill -"$sig" "$pid"
# hold_ticks 200 at 200 Hz: about 1 s more; a generous bound for a loaded machine.
for _ in $(seq 600); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
wait "$pid"; rc=$?
cat err.txt
[[ $rc -eq 0 ]] || { echo "FAIL: exit code $rc"; exit 1; }
final=$(grep "^softwalk-robot: stopped by" err.txt)
[[ -n "$final" ]] || { echo "FAIL: no final line"; exit 1; }
grep -qE "stopped by SIG$sig after [0-9]+ ticks \(200 held\)" <<<"$final" ||
  { echo "FAIL: not stopped by SIG$sig after 200 held ticks"; exit 1; }
grep -q "safe state damped_hold (applied damped_hold)" <<<"$final" || { echo "FAIL: safe state"; exit 1; }
grep -q "safety events 1," <<<"$final" || { echo "FAIL: a safety event besides the requested stop"; exit 1; }
ticks=$(sed -E 's/.* after ([0-9]+) ticks.*/\1/' <<<"$final")
# At least the 200 held ticks and about 2 s of running (400 ticks), with slack for a slow start.
[[ $ticks -ge 300 ]] || { echo "FAIL: only $ticks ticks"; exit 1; }
truth=$(grep "^softwalk-robot: ground truth at stop (mujoco)" err.txt)
grep -q ": standing$" <<<"$truth" || { echo "FAIL: the robot fell"; exit 1; }
tilt=$(sed -E 's/.* tilt ([0-9.]+) deg.*/\1/' <<<"$truth")
height=$(sed -E 's/.*COM height ([0-9.]+) m.*/\1/' <<<"$truth")
awk -v t="$tilt" -v h="$height" 'BEGIN { exit !(t < 15 && h > 0.6) }' ||
  { echo "FAIL: tilt $tilt deg or COM height $height m at stop"; exit 1; }
[[ -e MUJOCO_LOG.TXT ]] && { echo "FAIL: MUJOCO_LOG.TXT written"; exit 1; }
echo "ok: SIG$sig: clean stop after $ticks ticks, tilt $tilt deg, COM height $height m"
