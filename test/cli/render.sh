#!/usr/bin/env bash
# softwalk-sim --render writes PNG frames and a GIF, and rendering does not change the
# run: the summary is the same with and without it (wall-clock fields aside).
# Usage: render.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed -e 's/^duration_s: .*/duration_s: 1.0/' -e "s|^robot: .*|robot: $config/robots/hrp4/robot.yaml|" \
    -e "s|sizes_for_robot: \.\./robots|sizes_for_robot: $config/robots|" \
  "$config/scenarios/paper_gravel.yaml" > "$tmp/short.yaml"
"$sim" --scenario "$tmp/short.yaml" --seed 2 --quiet --summary "$tmp/plain.json" >/dev/null 2>&1
"$sim" --scenario "$tmp/short.yaml" --seed 2 --quiet --summary "$tmp/rendered.json" \
  --render "$tmp/frames" --render-fps 4 >/dev/null 2>&1
n=$(ls "$tmp/frames"/frame_*.png 2>/dev/null | wc -l)
[[ $n -ge 4 ]] || { echo "FAIL: $n frames"; exit 1; }
[[ -s "$tmp/frames/walk.gif" ]] || command -v convert >/dev/null || echo "note: no convert, no GIF"
[[ -s "$tmp/frames/walk.gif" ]] || ! command -v convert >/dev/null || { echo "FAIL: no walk.gif"; exit 1; }
strip() { grep -vE '"(wall_time_s|realtime_factor|tick_time_median_us|tick_time_max_us|tick_time_p99_us|physics_wall_time_s)"' "$1"; }
diff <(strip "$tmp/plain.json") <(strip "$tmp/rendered.json") || { echo "FAIL: rendering changed the run"; exit 1; }
echo "ok: $n frames, same run with and without rendering"
