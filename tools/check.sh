#!/usr/bin/env bash
# README command 2: install what is missing, build everything, run every test.
#
#   tools/check.sh                      Release build in build/, every test
#   tools/check.sh --sanitize address   AddressSanitizer + UndefinedBehaviorSanitizer build in
#                                       build-asan/, every test
#   tools/check.sh --sanitize thread    ThreadSanitizer build in build-tsan/, the tests that run
#                                       threads (telemetry publisher, LCM HAL and bridge,
#                                       softwalk-robot)
#   --unit                              with --sanitize: only the gtest unit suites (CI)
# A sanitizer report aborts the process that hit it (no recovery), so it fails its test.
# Suppressions, each with its reason: tools/sanitizers/.
set -euo pipefail
cd "$(dirname "$0")/.."

sanitize=""; unit=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sanitize)
      [[ $# -ge 2 ]] || { echo "check.sh: --sanitize needs address or thread" >&2; exit 2; }
      sanitize="$2"; shift 2 ;;
    --unit) unit=1; shift ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "check.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

tools/setup-deps.sh
if [[ -z "$sanitize" ]]; then
  [[ $unit -eq 0 ]] || { echo "check.sh: --unit goes with --sanitize" >&2; exit 2; }
  build_dir="${SOFTWALK_BUILD_DIR:-build}"
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build "$build_dir"
  ctest --test-dir "$build_dir" --output-on-failure -j2
  exit 0
fi

supp="$PWD/tools/sanitizers"
case "$sanitize" in
  address)
    build_dir="${SOFTWALK_BUILD_DIR:-build-asan}"; flags="address,undefined"
    export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
    export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    # The threaded tests are ThreadSanitizer's; everything else runs here.
    tests=(); build_targets=() ;;
  thread)
    build_dir="${SOFTWALK_BUILD_DIR:-build-tsan}"; flags="thread"
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
    tests=(-R 'TelemetryPublisher|TelemetryHandoff|StateTrigger|^lcm\.|^robot\.|^cli\.lcm_hal')
    # What those tests run, not the whole tree.
    build_targets=(softwalk_sim_tests softwalk_alloc_tests softwalk_lcm_tests softwalk_lcm_two_process
                   softwalk_robot_tests softwalk_robot_trigger_tests softwalk-robot softwalk-sim
                   softwalk-log-export) ;;
  *) echo "check.sh: --sanitize $sanitize: expected address or thread" >&2; exit 2 ;;
esac
# MuJoCo, LCM and the other system libraries are not instrumented; ours all are. -O1 with
# line tables: reports with file:line, asserts on, and half the compile time of -O2 -g.
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DSOFTWALK_SANITIZE="$flags" -DSOFTWALK_BUILD_BENCHMARKS=OFF
if [[ $unit -eq 1 ]]; then
  # The gtest suites only, without the simulator's: the core, the CAN HAL, identification.
  targets=(softwalk_core_tests softwalk_can_tests softwalk_identify_tests)
  cmake --build "$build_dir" --target "${targets[@]}"
  for t in "${targets[@]}"; do
    echo "check.sh: $t ($flags)"
    "$build_dir/test/$t" --gtest_brief=1
  done
  exit 0
fi
cmake --build "$build_dir" ${build_targets[@]+--target "${build_targets[@]}"}
# Instrumented code runs 2-10 times slower: the timeouts scale with it.
ctest --test-dir "$build_dir" --output-on-failure -j2 --timeout 1500 "${tests[@]}"
