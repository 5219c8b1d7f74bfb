#!/usr/bin/env bash
# The telemetry pipeline end to end: softwalk-sim --log writes a log of the paper's flat
# walk, the same run gives the same bytes, softwalk-plot turns it into the Fig. 8 PNGs, and
# bad input gives exit code 2. Usage: plot_tool.sh SIM CONFIG_DIR
set -u
sim="$1"; config="$2"
tools="$(cd "$(dirname "$sim")/../tools" 2>/dev/null && pwd)"
plot="$tools/softwalk-plot"
export_tool="$tools/softwalk-log-export"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp"

if ! "$sim" --help 2>&1 | grep -q -- '--log'; then
  echo "FAIL: $sim has no --log option"
  exit 1
fi
[[ -x "$plot" && -x "$export_tool" ]] || { echo "FAIL: $plot or $export_tool not built"; exit 1; }

"$sim" --scenario "$config/scenarios/paper_flat.yaml" --log "$tmp/x.lcmlog" --quiet
rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: softwalk-sim exit code $rc"; exit 1; }
[[ -s x.lcmlog ]] || { echo "FAIL: no log written"; exit 1; }

# Reproducible: simulated time stamps, no wall clock in the log.
"$sim" --scenario "$config/scenarios/paper_flat.yaml" --log "$tmp/y.lcmlog" --quiet
cmp -s x.lcmlog y.lcmlog || { echo "FAIL: two identical runs gave different logs"; exit 1; }

"$plot" x.lcmlog --out "$tmp/plots"
rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: softwalk-plot exit code $rc"; exit 1; }
for f in fig8 fig8a_zmp_com_x fig8b_zmp_com_y fig8c_vertical_force fig8d_cop_x fig8e_cop_y \
         fig8f_cop_left_sole fig8g_cop_right_sole zmp_lag; do
  png="plots/$f.png"
  [[ -f "$png" ]] || { echo "FAIL: $png missing"; exit 1; }
  [[ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" == "89504e470d0a1a0a" ]] ||
    { echo "FAIL: $png is not a PNG"; exit 1; }
  # A figure with axes, lines and text compresses to tens of kB; an empty one to a few.
  size=$(stat -c %s "$png")
  [[ $size -gt 20000 ]] || { echo "FAIL: $png is only $size bytes (empty figure?)"; exit 1; }
done
rows=$(($(wc -l < plots/csv/stabilizer.csv) - 1))
[[ $rows -ge 4000 ]] || { echo "FAIL: stabilizer.csv has $rows rows for a 22 s run at 200 Hz"; exit 1; }

# Bad input: exit code 2 and a message, never a crash.
expect2() {
  local what="$1"; shift
  "$@" > out.txt 2>&1
  local rc=$?
  [[ $rc -eq 2 ]] || { echo "FAIL: $what: exit code $rc, expected 2"; cat out.txt; exit 1; }
  [[ -s out.txt ]] || { echo "FAIL: $what: no message"; exit 1; }
}
head -c 50000 /dev/urandom > random.lcmlog
head -c $(($(stat -c %s x.lcmlog) / 2)) x.lcmlog > cut.lcmlog
expect2 "random bytes" "$plot" random.lcmlog --out "$tmp/p1"
expect2 "truncated log" "$plot" cut.lcmlog --out "$tmp/p2"
expect2 "truncated log (export)" "$export_tool" cut.lcmlog --csv "$tmp/c2"
expect2 "missing log" "$plot" nope.lcmlog --out "$tmp/p3"
expect2 "no --out" "$plot" x.lcmlog
expect2 "unknown option" "$plot" x.lcmlog --out "$tmp/p4" --bogus
"$plot" --help > help.txt 2>&1 || { echo "FAIL: --help exit code"; exit 1; }
grep -q "Usage: softwalk-plot" help.txt || { echo "FAIL: --help text"; exit 1; }
[[ ! -e "$tmp/p1/fig8.png" ]] || { echo "FAIL: figures written from random bytes"; exit 1; }
echo "ok: log reproducible, $rows ticks plotted, bad input refused"
