#!/usr/bin/env bash
# softwalk-robot-setup: HRP-4's URDF -> a robot.yaml in a temp folder, which --check runs in
# softwalk-sim (stands 10 s, walks 4 steps: HRP-4 is known to work); --help; a missing URDF,
# a missing --out and a missing robot file for --check exit 2 naming the file.
# Usage: robot_setup.sh SIM CONFIG_DIR  (the tool: $SOFTWALK_ROBOT_SETUP, else beside SIM's build)
set -u
sim="$1"; config="$2"
tool="${SOFTWALK_ROBOT_SETUP:-$(dirname "$sim")/../tools/softwalk-robot-setup}"
[[ -x "$tool" ]] || { echo "FAIL: no softwalk-robot-setup at $tool"; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

out=$("$tool" --help 2>&1); rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: --help exited $rc"; exit 1; }
grep -q -- "--check" <<< "$out" && grep -q -- "--knee-deg" <<< "$out" || { echo "FAIL: --help: $out"; exit 1; }

out=$("$tool" "$config/robots/hrp4/hrp4.urdf" --out "$tmp/hrp4.yaml" 2>&1); rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: setup on hrp4.urdf exited $rc: $out"; exit 1; }
grep -q "^base_link: body" "$tmp/hrp4.yaml" || { echo "FAIL: no base_link body"; cat "$tmp/hrp4.yaml"; exit 1; }
grep -q "^  left: \[L_HIP_Y, L_HIP_R, L_HIP_P, L_KNEE_P, L_ANKLE_P, L_ANKLE_R\]" "$tmp/hrp4.yaml" \
  || { echo "FAIL: left leg joints"; cat "$tmp/hrp4.yaml"; exit 1; }
grep -q "^  L_KNEE_P: 40$" "$tmp/hrp4.yaml" || { echo "FAIL: knee not at the default 40 deg"; exit 1; }
# The urdf key is relative to the output folder and resolves to the same file.
urdf=$(sed -n 's/^urdf: "\{0,1\}\([^" ]*\)"\{0,1\}.*/\1/p' "$tmp/hrp4.yaml")
[[ "$(cd "$tmp" && realpath "$urdf")" == "$(realpath "$config/robots/hrp4/hrp4.urdf")" ]] \
  || { echo "FAIL: urdf: $urdf does not resolve to hrp4.urdf from $tmp"; exit 1; }

# No overwrite without --force.
out=$("$tool" "$config/robots/hrp4/hrp4.urdf" --out "$tmp/hrp4.yaml" 2>&1); rc=$?
[[ $rc -eq 2 ]] && grep -q "force" <<< "$out" || { echo "FAIL: overwrite without --force: exit $rc: $out"; exit 1; }

out=$("$tool" --check "$tmp/hrp4.yaml" --sim "$sim" 2>&1); rc=$?
echo "$out"
[[ $rc -eq 0 ]] || { echo "FAIL: --check on the generated HRP-4 file exited $rc"; exit 1; }
grep -q "verdict: PASS" <<< "$out" && grep -q "4 steps" <<< "$out" || { echo "FAIL: --check verdict"; exit 1; }

# config/robots/g1/robot.yaml is the tool's output, unedited, for the options its README
# gives: regenerated beside a copy of the URDF, it is the same file.
mkdir -p "$tmp/g1" && cp "$config/robots/g1/g1_29dof.urdf" "$tmp/g1/"
opts=$(sed -n 's/^softwalk-robot-setup g1_29dof.urdf --out robot.yaml \(.*\)$/\1/p' "$config/robots/g1/README.md")
[[ -n "$opts" ]] || { echo "FAIL: config/robots/g1/README.md gives no softwalk-robot-setup command line"; exit 1; }
# shellcheck disable=SC2086
out=$("$tool" "$tmp/g1/g1_29dof.urdf" --out "$tmp/g1/robot.yaml" $opts 2>&1); rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: setup on the G1 URDF exited $rc: $out"; exit 1; }
diff -u "$config/robots/g1/robot.yaml" "$tmp/g1/robot.yaml" \
  || { echo "FAIL: config/robots/g1/robot.yaml is not what softwalk-robot-setup $opts writes"; exit 1; }

# Usage and configuration errors: exit 2, naming the file.
out=$("$tool" "$tmp/no_such.urdf" --out "$tmp/x.yaml" 2>&1); rc=$?
[[ $rc -eq 2 ]] || { echo "FAIL: missing URDF exited $rc, not 2: $out"; exit 1; }
grep -q "no_such.urdf" <<< "$out" || { echo "FAIL: missing URDF message: $out"; exit 1; }
[[ ! -e "$tmp/x.yaml" ]] || { echo "FAIL: a file was written for a missing URDF"; exit 1; }
out=$("$tool" "$config/robots/hrp4/hrp4.urdf" 2>&1); rc=$?
[[ $rc -eq 2 ]] && grep -q -- "--out" <<< "$out" || { echo "FAIL: no --out: exit $rc: $out"; exit 1; }
out=$("$tool" --check "$tmp/no_such.yaml" --sim "$sim" 2>&1); rc=$?
[[ $rc -eq 2 ]] && grep -q "no_such.yaml" <<< "$out" || { echo "FAIL: --check on a missing file: exit $rc: $out"; exit 1; }
out=$("$tool" --bogus 2>&1); rc=$?
[[ $rc -eq 2 ]] || { echo "FAIL: an unknown option exited $rc, not 2: $out"; exit 1; }
echo "ok: softwalk-robot-setup writes a robot file that stands and walks, and exits 2 on usage errors"
