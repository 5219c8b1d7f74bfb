#!/usr/bin/env bash
# Builds softwalk's libFuzzer targets (tools/fuzz/CMakeLists.txt) with clang-14, ASan and
# UBSan, in their own build directory: every library of ours carries libFuzzer's coverage
# instrumentation there, so that build is for fuzzing only.
#
#   tools/fuzz/build.sh [BUILD_DIR]      (default build-fuzz/)
# tools/fuzz/run.sh runs them. Needs clang-14 and libfuzzer-14-dev
# (sudo apt-get install clang-14 libfuzzer-14-dev).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
build="${1:-$repo/build-fuzz}"
cxx="${CXX_FUZZ:-clang++-14}"
cc="${CC_FUZZ:-clang-14}"
case "${1:-}" in -h|--help) sed -n 2,9p "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac

command -v "$cxx" >/dev/null && command -v "$cc" >/dev/null ||
  { echo "build.sh: $cxx or $cc not found (sudo apt-get install clang-14 libfuzzer-14-dev)" >&2; exit 2; }
[[ -f /usr/lib/llvm-14/lib/clang/14.0.6/lib/linux/libclang_rt.fuzzer-x86_64.a ]] ||
  ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-*.a >/dev/null 2>&1 ||
  { echo "build.sh: libFuzzer not found (sudo apt-get install libfuzzer-14-dev)" >&2; exit 2; }

cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DSOFTWALK_FUZZ=ON -DSOFTWALK_SANITIZE=address,undefined \
  -DSOFTWALK_BUILD_TESTS=OFF -DSOFTWALK_BUILD_BENCHMARKS=OFF
cmake --build "$build" --target fuzz_config fuzz_urdf_world fuzz_can_host fuzz_lcm_hal fuzz_telemetry_log
echo "build.sh: fuzzers in $build/tools/fuzz/"
