#!/usr/bin/env bash
# A log whose event header claims 2 GiB (found by the fuzzer: LCM's reader allocates the
# claimed length before checking the file) is refused with exit 2, quickly and without a
# huge allocation. Usage: log_export_lying_header.sh SIM CONFIG_DIR
set -u
sim="$1"
export_tool="$(dirname "$sim")/../tools/softwalk-log-export"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 - "$tmp/lie.lcmlog" <<'PY'
import struct, sys
marker = b"\xED\xA1\xDA\x01"
channel = b"SOFTWALK_METADATA"
# marker, event number, timestamp, channel length, data length (2 GiB), channel, 8 bytes
blob = marker + struct.pack(">qqii", 0, 0, len(channel), 0x7FFFFFF0) + channel + b"\0" * 8
open(sys.argv[1], "wb").write(blob)
PY
# A 400 MB address-space limit makes the 2 GiB allocation fail. Under AddressSanitizer, which
# reserves terabytes of shadow memory at start-up, its own allocation limit does the same.
if ldd "$export_tool" 2>/dev/null | grep -q libasan; then
  out=$(ASAN_OPTIONS="${ASAN_OPTIONS:-}:max_allocation_size_mb=400" "$export_tool" "$tmp/lie.lcmlog" --csv "$tmp/csv" 2>&1); rc=$?
else
  out=$( (ulimit -v 400000; "$export_tool" "$tmp/lie.lcmlog" --csv "$tmp/csv") 2>&1); rc=$?
fi
[[ $rc -eq 2 ]] || { echo "FAIL: exit $rc (expected 2): $out"; exit 1; }
grep -qE "claims|truncated|corrupt|no complete LCM event" <<<"$out" || { echo "FAIL: message: $out"; exit 1; }
echo "ok: $out"
