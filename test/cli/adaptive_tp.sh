#!/usr/bin/env bash
# Online T_p adaptation through the SocketCAN HAL (softwalk-sim --hal can): paper_gravel
# started at a quarter of the paper's T_p completes; the summary says the gains were
# adaptive and where they ended; the log carries the estimate, its confidence, the design
# T_p and the gains of every tick, the design moving from its start at no more than the
# configured rate, the gains those of the design T_p; a bad adaptation key is a usage error.
# Usage: adaptive_tp.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
export_tool="$(dirname "$sim")/../tools/softwalk-log-export"
py=/usr/bin/python3

"$sim" --scenario "$config/scenarios/paper_gravel.yaml" --hal can --seed 5 \
  --set controller.zmp_lag_adaptation.enabled=true --set controller.zmp_com.zmp_lag_s=0.0275 \
  --summary "$tmp/a.json" --log "$tmp/a.lcmlog" --quiet; rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: adaptive paper_gravel --hal can exit $rc"; cat "$tmp/a.json"; exit 1; }
"$export_tool" -q "$tmp/a.lcmlog" --csv "$tmp/csv" || { echo "FAIL: log export"; exit 1; }
$py - "$tmp/a.json" "$tmp/csv/stabilizer.csv" <<'PY' || exit 1
import csv, json, math, sys
s = json.load(open(sys.argv[1]))
problems = []
if not s["completed"] or s["fell"] or s["steps_completed"] != 4: problems.append("walk not completed")
if s["safety_events"] != 0: problems.append("safety events")
z = s["zmp_lag_estimate"]
if z["adaptive"] != 1: problems.append("summary does not say adaptive")
for a in "xy":
    if not 0.1 <= z[a + "_design_s"] <= 1.0: problems.append("final design T_p %s %g" % (a, z[a + "_design_s"]))
rows = list(csv.reader(open(sys.argv[2])))
head = [h.split("[")[0] for h in rows[0]]
col = {h: i for i, h in enumerate(head)}
for need in ["zmp_lag_estimate.x", "zmp_lag_confident.y", "zmp_lag_design.x", "zmp_com_gains.y.ki"]:
    if need not in col: problems.append("no column " + need)
if not problems:
    dt, rate = 0.005, 1.0  # control period, default max_log_rate_per_s
    for a in "xy":
        # From the controller's first tick on (the rows before it read 0).
        ticks = [r for r in rows[1:] if float(r[col["zmp_lag_design." + a]]) > 0.0]
        if len(ticks) < len(rows) - 3: problems.append("design %s zero on %d rows" % (a, len(rows) - 1 - len(ticks)))
        d = [float(r[col["zmp_lag_design." + a]]) for r in ticks]
        ki = [float(r[col["zmp_com_gains.%s.ki" % a]]) for r in ticks]
        if abs(d[0] - 0.0275) > 1e-12: problems.append("design %s starts at %g" % (a, d[0]))
        steps = [abs(math.log(d[k + 1] / d[k])) for k in range(len(d) - 1)]
        if max(steps) > rate * dt + 1e-8: problems.append("design %s moved %g in a tick" % (a, max(steps)))
        # k_i is proportional to T_p (section III-B): the same ratio on every tick (to the
        # CSV's 10 significant digits).
        ratios = [k / t for k, t in zip(ki, d)]
        if max(ratios) - min(ratios) > 1e-8 * abs(ratios[0]): problems.append("gains %s not those of the design" % a)
if problems: print("FAIL:", "; ".join(problems)); sys.exit(1)
print("ok: design T_p x %.3f y %.3f s at the end (start 0.0275), estimate x %.3f y %.3f s" % (
    z["x_design_s"], z["y_design_s"], z["x_s"], z["y_s"]))
PY

out=$("$sim" --scenario "$config/scenarios/paper_gravel.yaml" --set controller.zmp_lag_adaptation.max_s=0 --quiet 2>&1); rc=$?
[[ $rc -eq 2 && $out == *"zmp_lag_adaptation.max_s"* ]] || { echo "FAIL: bad max_s: exit $rc: $out"; exit 1; }
exit 0
