#!/usr/bin/env bash
# The controller through the SocketCAN HAL over socketpairs to the emulated servos
# (softwalk-sim --hal can): paper_gravel completes as through the direct HAL, with no
# safety event and every frame accounted for; the same seed gives the same log; in
# can_faults.yaml every fault kind is detected, reported as its safety event and ends in
# its documented safe state with no non-finite value; misuse is a usage error.
# Usage: can_hal.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3

"$sim" --scenario "$config/scenarios/paper_gravel.yaml" --hal can --seed 3 --summary "$tmp/a.json" \
  --log "$tmp/a.lcmlog" --quiet; rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: paper_gravel --hal can exit $rc"; cat "$tmp/a.json"; exit 1; }
$py - "$tmp/a.json" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
problems = []
if not s["completed"] or s["fell"] or s["steps_completed"] != 4: problems.append("walk not completed")
if s["com_error_rms_m"] > 0.02: problems.append("com error %g" % s["com_error_rms_m"])
if s["safety_events"] != 0 or s["safe_state"] != "normal": problems.append("safety events")
t = s["can_joint_totals"]
if any(t[k] for k in t): problems.append("link errors on a clean link: %s" % t)
if any(b["tx_dropped"] or b["bus_off_events"] for b in s["can_buses"]): problems.append("frames dropped")
if problems: print("FAIL:", "; ".join(problems)); print(json.dumps(s, indent=1)); sys.exit(1)
PY
"$sim" --scenario "$config/scenarios/paper_gravel.yaml" --hal can --seed 3 --log "$tmp/b.lcmlog" --quiet
cmp -s "$tmp/a.lcmlog" "$tmp/b.lcmlog" || { echo "FAIL: same seed, different log through --hal can"; exit 1; }

"$sim" --scenario "$config/scenarios/can_faults.yaml" --hal can --summary "$tmp/faults.json" --quiet; rc=$?
$py - "$tmp/faults.json" "$config/scenarios/can_faults.yaml" <<'PY' || exit 1
import json, sys, yaml
s = json.load(open(sys.argv[1]))
listed = yaml.safe_load(open(sys.argv[2]))["can"]["faults"]
kinds = {f["kind"] for f in listed}
need = {"drop", "duplicate", "delay", "corrupt_crc", "stuck", "servo_fault", "bus_off"}
problems = [] if need <= kinds else ["fault kinds missing: %s" % (need - kinds)]
if s["faults"] != len(listed): problems.append("%d episodes for %d faults" % (s["faults"], len(listed)))
for e, f in zip(s["episodes"], listed):
    what = "%s %s" % (e["fault_kind"], e["fault_target"])
    if not e["fault_injected"] or e["fault_frames_affected"] == 0 and e["fault_kind"] not in ("stuck", "servo_fault", "bus_off"):
        problems.append(what + ": not injected")
    if not e["detected"]: problems.append(what + ": not detected")
    if e["expected_event_count"] < 1: problems.append(what + ": no %s event" % f["expect_event"])
    if e["safe_state"] != f["expect_safe_state"]: problems.append(what + ": safe state %s, documented %s" % (e["safe_state"], f["expect_safe_state"]))
    if e["non_finite"]: problems.append(what + ": non-finite value")
    if e["safety_events"] < 1: problems.append(what + ": no safety event counted")
if not s["completed"] or s["faults_passed"] != len(listed): problems.append("faults_passed %d" % s["faults_passed"])
if problems: print("FAIL:", "; ".join(problems)); sys.exit(1)
print("ok: %d faults, each detected (%s) and in its safe state" % (len(listed), ", ".join(
    "%s->%s %.0f ms" % (e["fault_kind"], e["safe_state"], 1000 * e["detection_latency_s"]) for e in s["episodes"])))
PY
[[ $rc -eq 0 ]] || { echo "FAIL: can_faults exit $rc"; exit 1; }

out=$("$sim" --scenario "$config/scenarios/can_faults.yaml" --quiet 2>&1); rc=$?
[[ $rc -eq 2 && $out == *"--hal can"* ]] || { echo "FAIL: faults without --hal can: exit $rc: $out"; exit 1; }
out=$("$sim" --scenario "$config/scenarios/can_faults.yaml" --hal can --fault 99 --quiet 2>&1); rc=$?
[[ $rc -eq 2 && $out == *"lists"* ]] || { echo "FAIL: --fault 99: exit $rc: $out"; exit 1; }
out=$("$sim" --scenario "$config/scenarios/can_faults.yaml" --hal can --log "$tmp/x.lcmlog" --quiet 2>&1); rc=$?
[[ $rc -eq 2 && $out == *"--fault N"* ]] || { echo "FAIL: campaign with --log: exit $rc: $out"; exit 1; }
"$sim" --scenario "$config/scenarios/can_faults.yaml" --hal can --fault 9 --summary "$tmp/one.json" \
  --log "$tmp/one.lcmlog" --quiet || { echo "FAIL: one fault episode"; exit 1; }
[[ $($py -c "import json,sys; print(json.load(open(sys.argv[1]))['fault_kind'])" "$tmp/one.json") == bus_off ]] ||
  { echo "FAIL: --fault 9 is not the bus-off episode"; exit 1; }
# The HAL's counters are in the log (SOFTWALK_CAN_STATUS): the bus-off of can1 (bus 1) and
# its joints' status show, the other buses stay clean.
export_tool="$(dirname "$sim")/../tools/softwalk-log-export"
"$export_tool" "$tmp/one.lcmlog" --csv "$tmp/csv" --quiet || { echo "FAIL: the fault episode's log does not read back"; exit 1; }
$py - "$tmp/csv/can_status.csv" <<'PY' || exit 1
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
last = rows[-1]
col = lambda name: int(last[name])
bad = []
if len(rows) < 100: bad.append("%d rows" % len(rows))
if col("bus1.bus_off[-]") != 1 or col("bus1.bus_off_events[-]") != 1: bad.append("bus-off of bus 1 not recorded")
if col("bus0.bus_off[-]") or col("bus2.bus_off[-]") or col("bus3.bus_off[-]"): bad.append("bus-off on another bus")
if col("L_KNEE_P.joint_status[-]") != 3: bad.append("L_KNEE_P status %d, expected 3 (bus-off)" % col("L_KNEE_P.joint_status[-]"))
if col("R_KNEE_P.joint_status[-]") != 0: bad.append("R_KNEE_P status %d" % col("R_KNEE_P.joint_status[-]"))
if bad: print("FAIL: can_status.csv:", "; ".join(bad)); sys.exit(1)
PY
echo "ok: paper_gravel through --hal can, reproducible; every CAN fault detected and safe"
