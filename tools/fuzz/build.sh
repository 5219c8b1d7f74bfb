#!/usr/bin/env bash
# Builds the libFuzzer target over softwalk's telemetry decoding (fuzz_telemetry_log.cpp)
# with clang-14, ASan and UBSan, outside the CMake build: it compiles sim/telemetry_log.cpp
# directly against the lcm-gen'd headers of an existing build directory.
#
#   tools/fuzz/build.sh [BUILD_DIR] [OUT_DIR]
#     BUILD_DIR  a configured softwalk build with the types generated (default build/;
#                cmake --build BUILD_DIR --target softwalk_lcmtypes_gen)
#     OUT_DIR    where the fuzzer goes (default BUILD_DIR/fuzz)
#   tools/fuzz/run.sh runs it.
# Needs clang-14 and libfuzzer-14-dev (apt-get install clang-14 libfuzzer-14-dev).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "${1:-$repo/build}" 2>/dev/null && pwd) || { echo "build.sh: no build directory '${1:-$repo/build}'" >&2; exit 2; }
out="${2:-$build/fuzz}"
cxx="${CXX_FUZZ:-clang++-14}"

command -v "$cxx" >/dev/null || { echo "build.sh: $cxx not found (apt-get install clang-14 libfuzzer-14-dev)" >&2; exit 2; }
types="$build/lcmtypes/cpp"
[[ -f "$types/softwalk_lcm/log_metadata_t.hpp" ]] ||
  { echo "build.sh: $types has no generated types: cmake --build $build --target softwalk_lcmtypes_gen" >&2; exit 2; }

mkdir -p "$out"
flags=(-std=c++17 -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined
       -fno-sanitize-recover=undefined
       -I"$repo/sim" -I"$repo/core/include" -I"$repo/hal/include" -I"$repo/hal/mujoco/include"
       -I"$repo/sim/include" -isystem "$types" -isystem /usr/include/eigen3
       $(pkg-config --cflags lcm))
set -x
"$cxx" "${flags[@]}" "$here/fuzz_telemetry_log.cpp" "$repo/sim/telemetry_log.cpp" \
  -o "$out/fuzz_telemetry_log" $(pkg-config --libs lcm)
