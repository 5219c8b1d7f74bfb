#!/usr/bin/env bash
# The executables that need no simulator link no MuJoCo (docs/architecture.md): each
# argument is a binary whose ldd must not name libmujoco.
set -euo pipefail
status=0
for bin in "$@"; do
  if ldd "$bin" | grep -q libmujoco; then
    echo "FAIL: $bin links MuJoCo: $(ldd "$bin" | grep libmujoco)"
    status=1
  else
    echo "ok: $(basename "$bin") links no MuJoCo"
  fi
done
exit $status
