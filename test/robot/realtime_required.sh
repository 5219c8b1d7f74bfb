#!/usr/bin/env bash
# softwalk-robot with realtime.required: a real-time step that is not permitted is a
# configuration error (exit 2) with the call, the errno and the remedy; with required
# false the same step is a warning and the run goes on.
#   - SCHED_FIFO 99 as a user without the privilege (as root: setpriv or runuser to
#     nobody, RLIMIT_RTPRIO 0); skipped, with a note, where that user cannot be had or
#     may use SCHED_FIFO anyway;
#   - pinning to a CPU index that cannot exist (always).
# Usage: realtime_required.sh ROBOT CONFIG_DIR
set -u
robot="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
chmod 755 "$tmp"  # readable by the unprivileged user below
cd "$tmp"
failures=0
scenario="$config/scenarios/standing.yaml"

check() {  # check NAME CODE OUTPUT RC PATTERN...
  local name="$1" code="$2" out="$3" rc="$4"; shift 4
  if [[ $rc -ne $code ]]; then
    echo "FAIL: $name: exit $rc, expected $code. Output: $out"; failures=$((failures + 1)); return
  fi
  for p in "$@"; do
    grep -qF -- "$p" <<<"$out" || { echo "FAIL: $name: output lacks '$p': $out"; failures=$((failures + 1)); return; }
  done
  echo "ok: $name -> $rc: $(grep -m1 realtime <<<"$out")"
}

printf 'scenario: %s\nhal: {kind: mujoco}\nrealtime:\n  fifo_priority: 99\n  required: true\nduration_s: 1\n' \
  "$scenario" > fifo.yaml
printf 'scenario: %s\nhal: {kind: mujoco}\nrealtime:\n  cpu: 1023\n  required: true\nduration_s: 1\n' \
  "$scenario" > cpu.yaml
printf 'scenario: %s\nhal: {kind: mujoco}\nrealtime:\n  cpu: 1023\n  required: false\nduration_s: 0.5\nstop: {hold_ticks: 20}\n' \
  "$scenario" > cpu_optional.yaml
chmod 644 ./*.yaml

# A way to run as a user without real-time privileges.
unprivileged=()
if [[ $(id -u) -eq 0 ]]; then
  if setpriv --reuid=65534 --regid=65534 --clear-groups true 2>/dev/null; then
    unprivileged=(setpriv --reuid=65534 --regid=65534 --clear-groups)
  elif runuser -u nobody -- true 2>/dev/null; then
    unprivileged=(runuser -u nobody --)
  fi
else
  unprivileged=(env)  # already a user; RLIMIT_RTPRIO is lowered below
fi
fifo_test=yes
if [[ ${#unprivileged[@]} -eq 0 ]]; then
  echo "note: cannot become an unprivileged user here (no setpriv, no runuser): SCHED_FIFO case skipped"
  fifo_test=no
elif ! (ulimit -r 0 2>/dev/null; "${unprivileged[@]}" test -x "$robot" -a -r "$scenario" -a -r fifo.yaml); then
  echo "note: the unprivileged user cannot read $robot or the configs: SCHED_FIFO case skipped"
  fifo_test=no
elif (ulimit -r 0 2>/dev/null; "${unprivileged[@]}" chrt -f 99 true 2>/dev/null); then
  echo "note: SCHED_FIFO 99 is permitted even to the unprivileged user here: SCHED_FIFO case skipped"
  fifo_test=no
fi
if [[ $fifo_test == yes ]]; then
  out=$( (ulimit -r 0 2>/dev/null; exec "${unprivileged[@]}" timeout 120 "$robot" --config "$tmp/fifo.yaml") 2>&1); rc=$?
  check "fifo_priority 99 unprivileged, required" 2 "$out" "$rc" \
    "softwalk-robot: $tmp/fifo.yaml: realtime.fifo_priority: sched_setscheduler(SCHED_FIFO, priority 99) failed: Operation not permitted (EPERM)" \
    "run as root" "CAP_SYS_NICE" "ulimit -r 99" "rtprio 99" "/etc/security/limits.conf"
  [[ $(grep -c . <<<"$out") -eq 1 ]] || { echo "FAIL: more than one line: $out"; failures=$((failures + 1)); }
  grep -q "stopped by" <<<"$out" && { echo "FAIL: the runner ran"; failures=$((failures + 1)); }
fi

out=$(timeout 120 "$robot" --config "$tmp/cpu.yaml" 2>&1); rc=$?
check "cpu 1023, required" 2 "$out" "$rc" \
  "softwalk-robot: $tmp/cpu.yaml: realtime.cpu: sched_setaffinity(CPU 1023): CPU 1023 is not allowed for this process" \
  "allowed CPUs: "
grep -q "stopped by" <<<"$out" && { echo "FAIL: the runner ran"; failures=$((failures + 1)); }

out=$(timeout 120 "$robot" --config "$tmp/cpu_optional.yaml" 2>&1); rc=$?
check "cpu 1023, not required" 0 "$out" "$rc" \
  "softwalk-robot: warning: realtime.cpu: sched_setaffinity(CPU 1023): CPU 1023 is not allowed" \
  "(realtime.required is false: going on without it)" "stopped by duration_s after 120 ticks (20 held)" \
  "safe state damped_hold (applied damped_hold)" ": standing"

[[ -e MUJOCO_LOG.TXT ]] && { echo "FAIL: MUJOCO_LOG.TXT written"; failures=$((failures + 1)); }
[[ $failures -eq 0 ]] || exit 1
