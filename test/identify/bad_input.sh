#!/bin/bash
# softwalk-identify on bad input: a clear message and exit code 2, never a crash.
# Usage: bad_input.sh SOFTWALK_IDENTIFY SOFTWALK_SIM CONFIG_DIR
set -u
ident=$1; sim=$2; config=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
expect2() {  # name, expected message fragment, args...
  local name=$1 frag=$2; shift 2
  "$ident" "$@" > "$tmp/out" 2> "$tmp/err"; local rc=$?
  if [ $rc -ne 2 ] || ! grep -qi -- "$frag" "$tmp/err"; then
    echo "FAIL $name: rc=$rc, stderr: $(head -c 400 "$tmp/err")"; fail=1
  else
    echo "ok   $name: $(head -n1 "$tmp/err")"
  fi
}
expect2 missing "" --log "$tmp/nope.lcmlog"
: > "$tmp/empty.lcmlog"; expect2 empty "" --log "$tmp/empty.lcmlog"
head -c 100000 /dev/urandom > "$tmp/random.lcmlog"; expect2 random "" --log "$tmp/random.lcmlog"
expect2 usage "" --bogus
# A short real log (standing, no excitation) and damaged copies of it.
sed -e 's|^duration_s: .*|duration_s: 3.0|' -e "s|^robot: \.\./|robot: $config/|" \
  "$config/scenarios/standing.yaml" > "$tmp/stand.yaml"
"$sim" --scenario "$tmp/stand.yaml" --log "$tmp/stand.lcmlog" -q > /dev/null 2>&1
size=$(stat -c %s "$tmp/stand.lcmlog")
head -c $((size / 2 + 7)) "$tmp/stand.lcmlog" > "$tmp/trunc.lcmlog"; expect2 truncated "" --log "$tmp/trunc.lcmlog"
cp "$tmp/stand.lcmlog" "$tmp/corrupt.lcmlog"
head -c 4096 /dev/urandom | dd of="$tmp/corrupt.lcmlog" bs=1 seek=$((size / 3)) conv=notrunc 2> /dev/null
expect2 corrupt "" --log "$tmp/corrupt.lcmlog"
# A foreign LCM log: valid LCM event framing (sync word 0xEDA1DA01), unknown channel.
/usr/bin/python3 - "$tmp/foreign.lcmlog" <<'PY'
import struct, sys
with open(sys.argv[1], 'wb') as f:
    for i in range(10):
        ch = b'OTHER_ROBOT_POSE'; data = b'\x00' * 24
        f.write(struct.pack('>IqqII', 0xEDA1DA01, i, i * 1000, len(ch), len(data)) + ch + data)
PY
expect2 foreign "" --log "$tmp/foreign.lcmlog"
# Standing still: a valid log, nothing to identify.
expect2 no_excitation "determine nothing" --log "$tmp/stand.lcmlog"
# A stand log read with the offsets as displacement is still no excitation.
expect2 no_excitation_offsets "determine nothing" --log "$tmp/stand.lcmlog" --displacement commanded_offsets
exit $fail
