#!/usr/bin/env bash
# Runs the telemetry fuzzer built by tools/fuzz/build.sh for a while, seeded from a real
# softwalk log: one seed per channel payload (mode byte = channel) and the log's first
# events as a whole file (mode byte 0x80).
#
#   tools/fuzz/run.sh LOG [SECONDS] [BUILD_DIR]     (default 60 s, build/)
# Crash reproducers land in BUILD_DIR/fuzz/ (crash-*, leak-*, oom-*, timeout-*).
# Single allocations above FUZZ_MALLOC_LIMIT_MB (default 256) count as failures: a log
# must never make a reader allocate what a length field claims. FUZZ_FLAGS adds libFuzzer
# flags, e.g. FUZZ_FLAGS="-fork=1 -ignore_ooms=1" to keep going past a known OOM.
# Known-bad inputs to re-check: tools/fuzz/regressions/ (run the fuzzer on a file).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
log="${1:?usage: tools/fuzz/run.sh LOG [SECONDS] [BUILD_DIR]}"
seconds="${2:-60}"
build="${3:-$repo/build}"
fuzzer="$build/fuzz/fuzz_telemetry_log"
[[ -x "$fuzzer" ]] || { echo "run.sh: $fuzzer missing: tools/fuzz/build.sh $build" >&2; exit 2; }
[[ -f "$log" ]] || { echo "run.sh: no log '$log'" >&2; exit 2; }

corpus="$build/fuzz/corpus"
mkdir -p "$corpus"
python3 - "$log" "$corpus" <<'PY'
import struct, sys
log, corpus = sys.argv[1], sys.argv[2]
channels = ["SOFTWALK_ROBOT_STATE", "SOFTWALK_COMMAND_DESIRED", "SOFTWALK_COMMAND_APPLIED",
            "SOFTWALK_STABILIZER", "SOFTWALK_CONTROLLER_STATUS", "SOFTWALK_LOOP_TIMING",
            "SOFTWALK_SIM_TRUTH", "SOFTWALK_METADATA"]
seen, head = set(), b""
with open(log, "rb") as f:
    data = f.read(4 << 20)
pos, n = 0, 0
while pos + 28 <= len(data) and n < 40:
    marker, _, _, clen, dlen = struct.unpack(">IqqII", data[pos:pos + 28])
    if marker != 0xEDA1DA01 or pos + 28 + clen + dlen > len(data):
        break
    chan = data[pos + 28:pos + 28 + clen].decode()
    payload = data[pos + 28 + clen:pos + 28 + clen + dlen]
    if chan in channels and chan not in seen:
        seen.add(chan)
        with open(f"{corpus}/payload_{chan}", "wb") as out:
            out.write(bytes([channels.index(chan)]) + payload)
    pos += 28 + clen + dlen
    n += 1
# the metadata is large (the whole configuration): keep the log seed small
with open(f"{corpus}/log_head", "wb") as out:
    out.write(b"\x80" + data[:pos])
print(f"seeds: {len(seen)} payloads, a log of {n} events ({pos} bytes)")
PY
cd "$build/fuzz"
# shellcheck disable=SC2086
"$fuzzer" -max_total_time="$seconds" -max_len=200000 -rss_limit_mb=2048 \
  -malloc_limit_mb="${FUZZ_MALLOC_LIMIT_MB:-256}" -print_final_stats=1 ${FUZZ_FLAGS:-} "$corpus"
