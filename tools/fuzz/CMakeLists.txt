# Fuzz targets over every input softwalk takes from outside (docs/reliability.md):
#
#   fuzz_config          scenario, robot and CAN bus map YAML (loadSimScenario, loadBusMap)
#   fuzz_urdf_world      URDF -> kinematic model -> simulated world -> MuJoCo (MujocoHal::configure)
#   fuzz_can_host        CAN frames from the bus into the CAN HAL's decoders and host rules
#   fuzz_lcm_hal         LCM messages into the LCM HAL and its bridge
#   fuzz_telemetry_log   telemetry logs and payloads (the log reader)
#
# Each is one LLVMFuzzerTestOneInput. With SOFTWALK_FUZZ (Clang; tools/fuzz/build.sh) they
# link libFuzzer. Otherwise each links a replay main instead (fuzz_<name>_replay) and ctest
# runs it over the seed corpus and the regression inputs (fuzz.<name>): every bug a fuzzer
# found stays found, in every build, the sanitizer builds included.

set(SOFTWALK_FUZZ_TARGETS fuzz_config fuzz_urdf_world fuzz_can_host fuzz_lcm_hal fuzz_telemetry_log)
set(fuzz_libs_fuzz_config softwalk_sim_scenario softwalk_hal_can)
set(fuzz_libs_fuzz_urdf_world softwalk_hal_mujoco softwalk_run)
set(fuzz_libs_fuzz_can_host softwalk_hal_can)
set(fuzz_libs_fuzz_lcm_hal softwalk_hal_lcm)
set(fuzz_libs_fuzz_telemetry_log softwalk_telemetry)

foreach(t ${SOFTWALK_FUZZ_TARGETS})
  if(SOFTWALK_FUZZ)
    set(exe ${t})
    add_executable(${exe} ${t}.cpp)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe ${t}_replay)
    add_executable(${exe} ${t}.cpp replay_main.cpp)
  endif()
  target_link_libraries(${exe} PRIVATE ${fuzz_libs_${t}} softwalk_warnings)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/lcm)
  target_compile_definitions(${exe} PRIVATE SOFTWALK_FUZZ_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
  if(NOT SOFTWALK_FUZZ AND SOFTWALK_BUILD_TESTS)
    # A target's regressions/ directory exists once a fuzzer has found something in it.
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    endif()
    add_test(NAME fuzz.${t} COMMAND ${exe} ${inputs})
  endif()
endforeach()
