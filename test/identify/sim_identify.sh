#!/bin/bash
# Identification against the simulator: run config/scenarios/identify.yaml, identify, and
# require the vertical, roll and pitch stiffness of both soles within 15% of the summary's
# sole_model (the pad grid the simulator really has), a determined T_p on at least one
# axis, and the identification of the log within 5 s.
# Usage: sim_identify.sh SOFTWALK_IDENTIFY SOFTWALK_SIM CONFIG_DIR
set -eu
ident=$1; sim=$2; config=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$sim" --scenario "$config/scenarios/identify.yaml" --log "$tmp/id.lcmlog" --summary "$tmp/summary.json" -q || true
start=$(date +%s.%N)
set +e
"$ident" --log "$tmp/id.lcmlog" --out "$tmp/id.yaml"; rc=$?
set -e
end=$(date +%s.%N)
[ $rc -le 1 ] || { echo "FAIL: softwalk-identify exit $rc"; exit 1; }
/usr/bin/python3 - "$tmp/summary.json" "$tmp/id.yaml" "$start" "$end" <<'PY'
import json, sys, yaml
summary = json.load(open(sys.argv[1])); ident = yaml.safe_load(open(sys.argv[2]))
ok = True
model = summary["sole_model"]
for side in ("left", "right"):
    got = ident.get("sole_stiffness", {}).get(side, {})
    for key in ("vertical_N_per_m", "roll_Nm_per_rad", "pitch_Nm_per_rad"):
        if key not in got:
            print(f"FAIL {side}.{key}: not determined: {ident['not_determined'].get('sole_stiffness.%s.%s' % (side, key))}"); ok = False; continue
        err = got[key] / model[key] - 1.0
        good = abs(err) <= 0.15
        ok &= good
        print(f"{'ok  ' if good else 'FAIL'} {side}.{key}: {got[key]:.6g} vs sole_model {model[key]:.6g} ({100*err:+.1f}%)")
lag = ident.get("zmp_lag", {})
if not ("x_s" in lag or "y_s" in lag):
    print("FAIL: T_p determined on no axis"); ok = False
print("zmp_lag:", lag)
elapsed = float(sys.argv[4]) - float(sys.argv[3])
print(f"identification took {elapsed:.2f} s for {summary['sim_time_s']} s of log")
ok &= elapsed < 5.0 * summary["sim_time_s"] / 60.0 + 1.0
sys.exit(0 if ok else 1)
PY
