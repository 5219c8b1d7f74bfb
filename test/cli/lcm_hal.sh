#!/usr/bin/env bash
# The controller through the LCM HAL to the simulator as its bridge, in one process over
# memq (softwalk-sim --hal lcm): paper_gravel completes as through the direct HAL, every
# state accepted, none late or stale, no safety event; the same seed gives the same log.
# The bridge mode refuses a malformed URL. Usage: lcm_hal.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
scenario="$config/scenarios/paper_gravel.yaml"
"$sim" --scenario "$scenario" --hal lcm --seed 4 --summary "$tmp/a.json" --log "$tmp/a.lcmlog" --quiet; rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: paper_gravel --hal lcm exit $rc"; cat "$tmp/a.json"; exit 1; }
/usr/bin/python3 - "$tmp/a.json" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
h, b = s["lcm_host"], s["lcm_bridge"]
bad = []
if not s["completed"] or s["steps_completed"] != 4 or s["com_error_rms_m"] > 0.02: bad.append("walk")
if s["safety_events"]: bad.append("safety events")
if h["states_rejected"] or h["late"] or h["stale_reads"]: bad.append("host counters %s" % h)
if b["commands_rejected"] or b["watchdog_trips"] or b["commands_applied"] != 4400: bad.append("bridge counters %s" % b)
if bad: print("FAIL:", "; ".join(bad)); print(json.dumps(s, indent=1)); sys.exit(1)
PY
"$sim" --scenario "$scenario" --hal lcm --seed 4 --log "$tmp/b.lcmlog" --quiet
cmp -s "$tmp/a.lcmlog" "$tmp/b.lcmlog" || { echo "FAIL: same seed, different log through --hal lcm"; exit 1; }
out=$("$sim" --scenario "$scenario" --bridge nowhere --quiet 2>&1); rc=$?
[[ $rc -eq 2 && $out == *"expected an LCM URL"* ]] || { echo "FAIL: --bridge nowhere: exit $rc: $out"; exit 1; }
echo "ok: paper_gravel through --hal lcm (memq), reproducible"
