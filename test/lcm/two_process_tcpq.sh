#!/usr/bin/env bash
# The LCM HAL and its bridge in two processes over tcpq, inside a network namespace with
# only loopback (the TCPService relay binds every interface; nothing leaves the namespace,
# and no multicast is ever sent). The host checks every state and echo, the bridge's
# watchdog hold, and zero allocations in read()/write() (two_process_main.cpp).
# Usage: two_process_tcpq.sh HELPER [TICKS]
# Exit 77 (ctest SKIP_RETURN_CODE) when the namespace or the relay cannot be had here.
set -u
helper="$1"; ticks="${2:-500}"
port=7700
url="tcpq://127.0.0.1:$port"
jar=/usr/share/java/lcm.jar

if [[ "${SOFTWALK_IN_NETNS:-}" != 1 ]]; then
  command -v unshare >/dev/null || { echo "SKIP: unshare(1) not found (util-linux)"; exit 77; }
  if ! out=$(unshare -n true 2>&1); then
    echo "SKIP: unshare -n not permitted here ($out); needs root or user namespaces"; exit 77
  fi
  SOFTWALK_IN_NETNS=1 exec unshare -n bash "$0" "$@"
fi

command -v ip >/dev/null || { echo "SKIP: ip(8) not found (iproute2)"; exit 77; }
command -v java >/dev/null || { echo "SKIP: java not found (the tcpq relay is LCM's Java TCPService)"; exit 77; }
[[ -f $jar ]] || { echo "SKIP: $jar not found (liblcm-java)"; exit 77; }
ip link set lo up || { echo "SKIP: cannot bring up loopback in the namespace"; exit 77; }

tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

java -cp "$jar" lcm.lcm.TCPService "$port" >"$tmp/relay.log" 2>&1 &
relay=$!; pids+=("$relay")
# tcpq does not reconnect on its own while idle: start the sides once the relay listens.
for _ in $(seq 100); do
  (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break
  kill -0 "$relay" 2>/dev/null || { echo "FAIL: the relay exited"; cat "$tmp/relay.log"; exit 1; }
  sleep 0.1
done
(exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null || { echo "FAIL: the relay does not listen on $port"; cat "$tmp/relay.log"; exit 1; }

"$helper" bridge "$url" "$ticks" >"$tmp/bridge.log" 2>&1 &
bridge=$!; pids+=("$bridge")
"$helper" host "$url" "$ticks" >"$tmp/host.log" 2>&1
host_rc=$?
[[ $host_rc -eq 0 ]] || kill "$bridge" 2>/dev/null  # it would wait for a host that is gone
wait "$bridge"; bridge_rc=$?
pids=("$relay")

cat "$tmp/host.log" "$tmp/bridge.log"
if [[ $host_rc -ne 0 || $bridge_rc -ne 0 ]]; then
  echo "FAIL: host exit $host_rc, bridge exit $bridge_rc"
  echo "--- relay"; cat "$tmp/relay.log"
  exit 1
fi
echo "ok: $ticks ticks over $url between two processes"
