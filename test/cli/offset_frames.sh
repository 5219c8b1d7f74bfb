#!/usr/bin/env bash
# Robot frames given as offsets on links (robot.yaml frames.<key>: {link, xyz_m, rpy_rad}):
# HRP-4 with its sole, F/T and IMU frames rebuilt as offsets on their parent links (the
# URDF's own frame links unused) walks paper_gravel as the robot with the links does, in
# the simulator (soft pads on the added sole frame, F/T sensors at the added frames) and
# the controller; a frame on a link the URDF lacks is a configuration error naming it.
# Usage: offset_frames.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed -e "s|^urdf: hrp4.urdf|urdf: $config/robots/hrp4/hrp4.urdf|" \
    -e "s|^  left_sole: l_sole .*|  left_sole: {link: L_FOOT_LINK, xyz_m: [0, 0, -0.038]}|" \
    -e "s|^  right_sole: r_sole .*|  right_sole: {link: R_FOOT_LINK, xyz_m: [0, 0, -0.038]}|" \
    -e "s|^  left_ft_sensor: l_ankle_ft .*|  left_ft_sensor: {link: L_FOOT_LINK}|" \
    -e "s|^  right_ft_sensor: r_ankle_ft .*|  right_ft_sensor: {link: R_FOOT_LINK}|" \
    -e "s|^  imu: imu .*|  imu: {link: body, xyz_m: [-0.0325, 0, 0.1095]}|" \
    "$config/robots/hrp4/robot.yaml" > "$tmp/robot.yaml"
[[ $(grep -c "^  [a-z_]*: {link:" "$tmp/robot.yaml") -eq 5 ]] || { echo "FAIL: the frames were not rewritten"; cat "$tmp/robot.yaml"; exit 1; }
for r in links offsets; do
  robot="$config/robots/hrp4/robot.yaml"; [[ $r == offsets ]] && robot="$tmp/robot.yaml"
  "$sim" --scenario "$config/scenarios/paper_gravel.yaml" --seed 2 --quiet --set "robot=$robot" \
    --summary "$tmp/$r.json" || { echo "FAIL: paper_gravel with the $r robot exited $?"; exit 1; }
done
python3 - "$tmp" <<'PY' || exit 1
import json, sys
a, b = (json.load(open(f"{sys.argv[1]}/{r}.json")) for r in ("links", "offsets"))
assert a["completed"] and b["completed"], (a["completed"], b["completed"])
assert a["steps_completed"] == b["steps_completed"] == 4, (a["steps_completed"], b["steps_completed"])
for key in ("com_error_rms_m", "zmp_error_rms_m", "max_tilt_deg"):
    assert abs(a[key] - b[key]) <= 1e-6 * max(1.0, abs(a[key])), (key, a[key], b[key])
print(f"ok: the same walk with frames as offsets: COM error {b['com_error_rms_m']:.6f} m")
PY
sed -e "s|{link: body, xyz_m|{link: NO_SUCH_LINK, xyz_m|" "$tmp/robot.yaml" > "$tmp/bad.yaml"
out=$("$sim" --scenario "$config/scenarios/paper_flat.yaml" --quiet --set "robot=$tmp/bad.yaml" 2>&1); rc=$?
[[ $rc -eq 2 ]] || { echo "FAIL: a frame on a missing link exited $rc, not 2: $out"; exit 1; }
grep -q 'frames.imu of .*no link named "NO_SUCH_LINK"' <<< "$out" || { echo "FAIL: message: $out"; exit 1; }
echo "ok: $out"
