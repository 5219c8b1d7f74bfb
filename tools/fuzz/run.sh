#!/usr/bin/env bash
# Runs softwalk's fuzzers (built by tools/fuzz/build.sh) for a while each, keeping a working
# corpus per target across runs and a tally of every run.
#
#   tools/fuzz/run.sh (--all | TARGET...) [--time S] [--build DIR] [--log LOG]
#     --all        fuzz_config fuzz_urdf_world fuzz_can_host fuzz_lcm_hal fuzz_telemetry_log
#     --time S     seconds per target (default 60)
#     --build DIR  the fuzz build (default build-fuzz/)
#     --log LOG    a softwalk log to seed fuzz_telemetry_log from (one seed per channel
#                  payload and the log's first events)
# Seeds: tools/fuzz/corpus/<target>/ and tools/fuzz/regressions/<target>/ from the tree, plus
# config/'s scenarios, robots and bus maps (fuzz_config) and URDFs (fuzz_urdf_world).
# Working corpora: BUILD/fuzz-corpus/<target>/. Crash, leak, OOM and timeout reproducers:
# BUILD/fuzz-artifacts/<target>/. Every run appends a line to BUILD/fuzz-runs.tsv (date,
# target, seconds asked, executions, corpus files, result, CPU seconds used);
# `tools/fuzz/run.sh --tally [--build DIR]` sums it per target.
# A finding becomes a fixed bug and its reproducer a file in tools/fuzz/regressions/<target>/,
# which ctest replays (fuzz.<target>) in every build.
# Exit: 0 when every target ran clean, 1 when one found something, 2 on usage errors.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
all=(fuzz_config fuzz_urdf_world fuzz_can_host fuzz_lcm_hal fuzz_telemetry_log)
targets=(); seconds=60; build="$repo/build-fuzz"; log=""; tally=0
usage() { sed -n 2,20p "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --all) targets=("${all[@]}"); shift ;;
    --time) [[ $# -ge 2 && "$2" =~ ^[0-9]+$ && "$2" -gt 0 ]] || { echo "run.sh: --time needs a positive number of seconds" >&2; exit 2; }
            seconds="$2"; shift 2 ;;
    --build) [[ $# -ge 2 ]] || { echo "run.sh: --build needs a directory" >&2; exit 2; }
             build="$2"; shift 2 ;;
    --log) [[ $# -ge 2 && -f "$2" ]] || { echo "run.sh: --log needs an existing softwalk log" >&2; exit 2; }
           log="$2"; shift 2 ;;
    --tally) tally=1; shift ;;
    -h|--help) usage; exit 0 ;;
    fuzz_*) [[ " ${all[*]} " == *" $1 "* ]] || { echo "run.sh: unknown target '$1' (expected one of: ${all[*]})" >&2; exit 2; }
            targets+=("$1"); shift ;;
    *) echo "run.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
runs="$build/fuzz-runs.tsv"
if [[ $tally -eq 1 ]]; then
  [[ -f "$runs" ]] || { echo "run.sh: no runs recorded in $runs" >&2; exit 2; }
  printf "%-20s %10s %12s %14s %8s %s\n" target seconds cpu_seconds executions corpus "runs with findings"
  awk -F'\t' 'NR > 1 { s[$2] += $3; u[$2] += $7; e[$2] += $4; c[$2] = $5; if ($6 != "clean") f[$2]++ }
    END { for (t in s) printf "%-20s %10d %12d %14d %8d %d\n", t, s[t], u[t], e[t], c[t], f[t] + 0 }' "$runs" | sort
  exit 0
fi
[[ ${#targets[@]} -gt 0 ]] || { echo "run.sh: name the targets or --all" >&2; usage >&2; exit 2; }

bin="$build/tools/fuzz"
for t in "${targets[@]}"; do
  [[ -x "$bin/$t" ]] || { echo "run.sh: $bin/$t missing: tools/fuzz/build.sh $build" >&2; exit 2; }
done

# Seeds taken from the repository's own files, made per run (they follow config/).
seed_config() {
  local out="$1" f
  for f in "$repo"/config/scenarios/*.yaml; do
    { printf '\x00'; cat "$f"; } > "$out/scenario_$(basename "$f" .yaml)"
  done
  for f in "$repo"/config/robots/*/robot.yaml; do
    { printf '\x01'; cat "$f"; } > "$out/robot_$(basename "$(dirname "$f")")"
  done
  { printf '\x02'; cat "$repo/config/robots/hrp4/can_bus.yaml"; } > "$out/bus_map_hrp4"
}
seed_urdf() {
  local out="$1" f
  for f in "$repo"/config/robots/*/*.urdf; do
    { printf '\x01'; cat "$f"; } > "$out/rigid_$(basename "$f" .urdf)"
    { printf '\x00'; cat "$f"; } > "$out/soft_$(basename "$f" .urdf)"
  done
}
seed_log() {  # one seed per channel payload (mode byte = channel) and the log's head (0x80)
  python3 - "$1" "$2" <<'PY'
import struct, sys
log, out = sys.argv[1], sys.argv[2]
channels = ["SOFTWALK_ROBOT_STATE", "SOFTWALK_COMMAND_DESIRED", "SOFTWALK_COMMAND_APPLIED",
            "SOFTWALK_STABILIZER", "SOFTWALK_CONTROLLER_STATUS", "SOFTWALK_LOOP_TIMING",
            "SOFTWALK_SIM_TRUTH", "SOFTWALK_METADATA", "SOFTWALK_CAN_STATUS"]
seen = set()
data = open(log, "rb").read(4 << 20)
pos, n = 0, 0
while pos + 28 <= len(data) and n < 40:
    marker, _, _, clen, dlen = struct.unpack(">IqqII", data[pos:pos + 28])
    if marker != 0xEDA1DA01 or pos + 28 + clen + dlen > len(data):
        break
    chan = data[pos + 28:pos + 28 + clen].decode()
    payload = data[pos + 28 + clen:pos + 28 + clen + dlen]
    if chan in channels and chan not in seen:
        seen.add(chan)
        open(f"{out}/payload_{chan}", "wb").write(bytes([channels.index(chan)]) + payload)
    pos += 28 + clen + dlen
    n += 1
open(f"{out}/log_head", "wb").write(b"\x80" + data[:pos])
PY
}

max_len() {
  case "$1" in
    fuzz_config) echo 32768 ;; fuzz_urdf_world) echo 65536 ;; fuzz_can_host) echo 4096 ;;
    fuzz_lcm_hal) echo 8192 ;; fuzz_telemetry_log) echo 200000 ;;
  esac
}
# Per-input time limit [s]: a URDF world compiles a whole MuJoCo model.
time_limit() { case "$1" in fuzz_urdf_world) echo 30 ;; *) echo 10 ;; esac; }
# libFuzzer re-runs an input under LeakSanitizer whenever it ends with more allocations
# than frees. Each LCM instance leaves GLib's caches a little larger (reachable, never a
# leak: thousands of such checks found none), which made every input pay a full heap scan
# (14 times slower). Leaks are still checked at exit, and on every input by the replay
# under ASan (fuzz.fuzz_lcm_hal in tools/check.sh --sanitize address).
leak_flag() { case "$1" in fuzz_lcm_hal) echo -detect_leaks=0 ;; *) echo -detect_leaks=1 ;; esac; }

[[ -f "$runs" ]] || printf 'date\ttarget\tseconds\texecutions\tcorpus\tresult\tcpu_seconds\n' > "$runs"
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1"
# The same leak suppressions as the sanitizer builds, each with its reason (urdfdom's own).
export LSAN_OPTIONS="suppressions=$repo/tools/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
for t in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$t"; artifacts="$build/fuzz-artifacts/$t"; seeds="$build/fuzz-seeds/$t"
  mkdir -p "$corpus" "$artifacts" "$seeds"
  case "$t" in
    fuzz_config) seed_config "$seeds" ;;
    fuzz_urdf_world) seed_urdf "$seeds" ;;
    fuzz_telemetry_log) [[ -z "$log" ]] || seed_log "$log" "$seeds" ;;
  esac
  dirs=("$corpus" "$seeds")
  for d in "$here/corpus/$t" "$here/regressions/$t"; do [[ -d "$d" ]] && dirs+=("$d"); done
  echo "run.sh: $t for ${seconds} s"
  out="$build/fuzz-artifacts/$t.last.log"
  set +e
  # Single allocations above 256 MB count as findings: no input may make us allocate what a
  # length field claims.
  /usr/bin/time -f '%U %S' -o "$out.cpu" "$bin/$t" -max_total_time="$seconds" -max_len="$(max_len "$t")" -timeout="$(time_limit "$t")" \
    -rss_limit_mb=2048 -malloc_limit_mb=256 -print_final_stats=1 "$(leak_flag "$t")" \
    -artifact_prefix="$artifacts/" "${dirs[@]}" > "$out" 2>&1
  rc=$?
  set -e
  execs=$(awk '/stat::number_of_executed_units/ { print $2 }' "$out" | tail -1)
  files=$(find "$corpus" -type f | wc -l)
  cpu=$(awk 'END { printf "%d", $1 + $2 }' "$out.cpu" 2>/dev/null || echo 0)
  result=clean
  if [[ $rc -ne 0 ]]; then
    result="finding(rc=$rc)"; status=1
    grep -E "^==[0-9]+==ERROR|SUMMARY|oracle failed|Test unit written" "$out" | head -5 >&2 || true
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$t" "$seconds" "${execs:-0}" "$files" "$result" "${cpu:-0}" >> "$runs"
  echo "run.sh: $t: ${execs:-0} executions, $files corpus files, $result (log: $out)"
done
exit $status
