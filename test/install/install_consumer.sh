#!/usr/bin/env bash
# install_consumer.sh BUILD_DIR SOURCE_DIR [CMAKE]: installs a built softwalk tree into a
# fresh prefix, checks the layout and the exported package, then configures, builds and
# runs test/install/consumer against the prefix alone (find_package(softwalk)). The
# consumer loads the installed HRP-4 robot.yaml and must print the URDF's mass, 38.1 kg.
# Run after a full build (cmake --install needs every installed target built).
set -euo pipefail

[[ $# -ge 2 ]] || { echo "usage: $0 BUILD_DIR SOURCE_DIR [CMAKE]" >&2; exit 2; }
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
cmake=${3:-cmake}

tmp=$(mktemp -d "${TMPDIR:-/tmp}/softwalk-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"

fail() { echo "install_consumer: $*" >&2; exit 1; }

"$cmake" --install "$build" --prefix "$prefix" > "$tmp/install.log" ||
  { cat "$tmp/install.log" >&2; fail "cmake --install failed"; }

# Layout.
for f in include/softwalk/kinematics.hpp include/softwalk/hal/types.hpp \
         include/softwalk/sim/mujoco_hal.hpp include/softwalk/sim/world.hpp \
         include/softwalk_lcm/robot_state_t.hpp share/java/softwalk_lcmtypes.jar \
         lib/libsoftwalk_core.a lib/libsoftwalk_config.a lib/libsoftwalk_hal_api.a \
         lib/cmake/softwalk/softwalkConfig.cmake lib/cmake/softwalk/softwalkConfigVersion.cmake \
         lib/cmake/softwalk/softwalkTargets.cmake \
         share/softwalk/config/robots/hrp4/robot.yaml share/softwalk/config/robots/hrp4/hrp4.urdf \
         share/softwalk/config/scenarios/paper_gravel.yaml \
         lib/libsoftwalk_hal_can.a share/softwalk/config/robots/hrp4/can_bus.yaml \
         lib/libsoftwalk_hal_lcm.a include/softwalk/hal/lcm_hal.hpp include/softwalk_lcm/hal_state_t.hpp \
         bin/softwalk-sim bin/softwalk-robot bin/softwalk-log-export bin/softwalk-plot bin/softwalk_plot.py; do
  [[ -e "$prefix/$f" ]] || fail "missing after install: $f"
done
for x in bin/softwalk-sim bin/softwalk-robot bin/softwalk-log-export bin/softwalk-plot; do
  [[ -x "$prefix/$x" ]] || fail "not executable: $x"
done
ls "$prefix"/include/softwalk/hal/can/*.hpp > /dev/null 2>&1 || fail "no CAN protocol headers installed"

# The exported targets must not name the build or source tree, nor our warning target.
cmake_files=("$prefix"/lib/cmake/softwalk/*.cmake)
if grep -n -e "$build" -e "$src" -e softwalk_warnings -e '-Wold-style-cast' "${cmake_files[@]}"; then
  fail "the installed CMake package refers to the build/source tree or the warning flags"
fi

# The consumer, from the prefix only.
"$cmake" -S "$src/test/install/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DSOFTWALK_CONSUMER_SIM=ON -DCMAKE_BUILD_TYPE=Release > "$tmp/configure.log" 2>&1 ||
  { cat "$tmp/configure.log" >&2; fail "configuring the consumer failed"; }
grep -q "softwalk_DIR:PATH=$prefix/lib/cmake/softwalk" "$tmp/consumer/CMakeCache.txt" ||
  fail "the consumer did not find softwalk in the prefix: $(grep softwalk_DIR "$tmp/consumer/CMakeCache.txt")"
"$cmake" --build "$tmp/consumer" -j2 > "$tmp/build.log" 2>&1 ||
  { cat "$tmp/build.log" >&2; fail "building the consumer failed"; }

# Run it on the installed description (its URDF resolved relative to the installed YAML).
out=$("$tmp/consumer/softwalk_consumer") || fail "the consumer failed: $out"
echo "$out"
[[ "$out" == *"urdf $prefix/share/softwalk/config/robots/hrp4/hrp4.urdf "* ]] ||
  fail "the consumer did not use the installed URDF"
mass=$(sed -n 's/.* mass_kg \([0-9.]*\)$/\1/p' <<< "$out")
[[ -n "$mass" ]] || fail "no mass printed"
awk -v m="$mass" 'BEGIN { exit !(m > 38.0 && m < 38.2) }' || fail "mass $mass kg, expected 38.1 +- 0.1"
[[ "$out" == *"can buses 4 joints 30"* ]] || fail "the consumer did not load the installed CAN bus map"

# The sim component: same description, MuJoCo world built from the installed URDF.
out_sim=$("$tmp/consumer/softwalk_consumer_sim") || fail "the sim consumer failed: $out_sim"
echo "$out_sim"

echo "install_consumer: OK (mass $mass kg)"
