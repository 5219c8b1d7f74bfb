include(GoogleTest)

# The shared rig: a scenario's controller against its simulated robot, through the run
# library as softwalk-sim runs it (test/rig/sim_rig.hpp).
add_library(softwalk_test_rig STATIC rig/sim_rig.cpp)
target_include_directories(softwalk_test_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/rig)
target_link_libraries(softwalk_test_rig PUBLIC softwalk_run_sim PRIVATE softwalk_warnings)
target_compile_definitions(softwalk_test_rig PRIVATE SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")

# Controller tests: no simulator.
file(GLOB SOFTWALK_CORE_TESTS CONFIGURE_DEPENDS core/*.cpp)
add_executable(softwalk_core_tests ${SOFTWALK_CORE_TESTS})
# Scenario files are read with the world's keys too (softwalk_sim_scenario: no MuJoCo).
target_link_libraries(softwalk_core_tests PRIVATE softwalk_core softwalk_config softwalk_sim_scenario
  GTest::gtest_main softwalk_warnings)
target_compile_definitions(softwalk_core_tests PRIVATE
  SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}"
  SOFTWALK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(softwalk_core_tests DISCOVERY_TIMEOUT 60)

# Tests against MuJoCo: kinematics cross-checks, the MuJoCo HAL, simulation runs.
file(GLOB SOFTWALK_SIM_TESTS CONFIGURE_DEPENDS sim/*.cpp)
if(SOFTWALK_SIM_TESTS)
  add_executable(softwalk_sim_tests ${SOFTWALK_SIM_TESTS})
  target_link_libraries(softwalk_sim_tests PRIVATE softwalk_test_rig softwalk_render softwalk_sim
    GTest::gtest_main softwalk_warnings)
  target_compile_definitions(softwalk_sim_tests PRIVATE
    SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}"
    SOFTWALK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(softwalk_sim_tests DISCOVERY_TIMEOUT 60)
endif()

# Heap-allocation counting replaces the global operator new and malloc: its own binary.
file(GLOB SOFTWALK_ALLOC_TESTS CONFIGURE_DEPENDS alloc/*.cpp)
if(SOFTWALK_ALLOC_TESTS)
  add_executable(softwalk_alloc_tests ${SOFTWALK_ALLOC_TESTS})
  target_link_libraries(softwalk_alloc_tests PRIVATE softwalk_test_rig GTest::gtest_main softwalk_warnings)
  target_compile_definitions(softwalk_alloc_tests PRIVATE
    SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
  gtest_discover_tests(softwalk_alloc_tests DISCOVERY_TIMEOUT 60)
endif()

# Servo protocol codec: golden bytes of every worked example in hal/can/PROTOCOL.md, round
# trips, saturation, non-finite inputs, CRC and counter checks, the HRP-4 bus budget; the
# SocketCAN HAL over socketpairs against scripted servos (host rules, lifecycle).
file(GLOB SOFTWALK_CAN_TESTS CONFIGURE_DEPENDS can/*.cpp)
if(SOFTWALK_CAN_TESTS)
  add_executable(softwalk_can_tests ${SOFTWALK_CAN_TESTS})
  target_link_libraries(softwalk_can_tests PRIVATE softwalk_can_protocol softwalk_hal_can softwalk_yaml
    GTest::gtest_main softwalk_warnings)
  target_compile_definitions(softwalk_can_tests PRIVATE SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
  gtest_discover_tests(softwalk_can_tests DISCOVERY_TIMEOUT 60)
endif()

# Identification (tools/identify): synthetic recovery, the controller round trip, bad
# input, and identification against the simulator's own sole model.
file(GLOB SOFTWALK_IDENTIFY_TESTS CONFIGURE_DEPENDS identify/*.cpp)
if(SOFTWALK_IDENTIFY_TESTS AND TARGET softwalk_identify)
  add_executable(softwalk_identify_tests ${SOFTWALK_IDENTIFY_TESTS})
  target_link_libraries(softwalk_identify_tests PRIVATE softwalk_identify softwalk_core
    GTest::gtest_main softwalk_warnings)
  gtest_discover_tests(softwalk_identify_tests DISCOVERY_TIMEOUT 60)
  foreach(t bad_input sim_identify)
    add_test(NAME identify.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/identify/${t}.sh
      $<TARGET_FILE:softwalk-identify> $<TARGET_FILE:softwalk-sim> ${SOFTWALK_SOURCE_CONFIG_DIR})
  endforeach()
  set_tests_properties(identify.sim_identify PROPERTIES TIMEOUT 240)
endif()

# softwalk-robot-setup (tools/robot_setup): structure, frames, half-sitting, servos and
# inertia checks on HRP-4, the G1 (config/robots/g1) and small URDFs.
if(TARGET softwalk_robot_setup)
  add_executable(softwalk_robot_setup_tests tools/robot_setup_test.cpp)
  target_link_libraries(softwalk_robot_setup_tests PRIVATE softwalk_robot_setup softwalk_config
    GTest::gtest_main softwalk_warnings)
  target_compile_definitions(softwalk_robot_setup_tests PRIVATE SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
  gtest_discover_tests(softwalk_robot_setup_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX robot_setup.)
endif()

# Command-line behaviour of the executables (exit codes, messages).
file(GLOB SOFTWALK_CLI_TESTS CONFIGURE_DEPENDS cli/*.sh)
if(NOT TARGET softwalk-sim)
  set(SOFTWALK_CLI_TESTS)
endif()
foreach(t ${SOFTWALK_CLI_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${t} $<TARGET_FILE:softwalk-sim> ${SOFTWALK_SOURCE_CONFIG_DIR})
endforeach()
# A signal mid-run leaves a whole log and an interrupted summary (test/sim/signal_log.sh).
if(TARGET softwalk-sim AND TARGET softwalk-log-export)
  foreach(sig INT TERM)
    add_test(NAME sim.log_on_SIG${sig} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/signal_log.sh
      $<TARGET_FILE:softwalk-sim> $<TARGET_FILE:softwalk-log-export> ${SOFTWALK_SOURCE_CONFIG_DIR} ${sig})
  endforeach()
endif()
# cli.robot_setup (test/cli/robot_setup.sh) runs softwalk-robot-setup too.
if(TEST cli.robot_setup AND TARGET softwalk-robot-setup)
  set_tests_properties(cli.robot_setup PROPERTIES TIMEOUT 300
    ENVIRONMENT SOFTWALK_ROBOT_SETUP=$<TARGET_FILE:softwalk-robot-setup>)
endif()

# softwalk-bench: Google Benchmark timings of the real-time components. Not a test: run it
# by hand (build/test/softwalk-bench) and read the medians.
if(SOFTWALK_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB SOFTWALK_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  add_executable(softwalk-bench ${SOFTWALK_BENCH_SOURCES})
  target_link_libraries(softwalk-bench PRIVATE softwalk_test_rig benchmark::benchmark softwalk_warnings)
  target_compile_definitions(softwalk-bench PRIVATE SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
endif()

# cmake --install into a scratch prefix, then an outside project built against it.
add_test(NAME install.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_consumer.sh
  ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${CMAKE_COMMAND})
set_tests_properties(install.consumer PROPERTIES TIMEOUT 300)

# softwalk-robot (tools/robot): the pacer and the real-time helpers (gtest), and the
# runner's command line, signal stop and real-time permission errors (shell).
if(TARGET softwalk-robot)
  add_executable(softwalk_robot_tests robot/pacer_test.cpp robot/realtime_test.cpp robot/state_trigger_test.cpp)
  target_link_libraries(softwalk_robot_tests PRIVATE softwalk_robot_rt GTest::gtest_main softwalk_warnings)
  gtest_discover_tests(softwalk_robot_tests DISCOVERY_TIMEOUT 60)
  # pacing.mode state_triggered: the trigger on the LCM HAL, a fake bridge on another thread.
  if(TARGET softwalk_hal_lcm)
    add_executable(softwalk_robot_trigger_tests robot/state_trigger_lcm_test.cpp)
    target_include_directories(softwalk_robot_trigger_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/lcm)
    target_link_libraries(softwalk_robot_trigger_tests PRIVATE softwalk_robot_rt softwalk_hal_lcm GTest::gtest_main
      softwalk_warnings)
    gtest_discover_tests(softwalk_robot_trigger_tests DISCOVERY_TIMEOUT 60)
  endif()
  add_test(NAME robot.usage_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot/usage_errors.sh
    $<TARGET_FILE:softwalk-robot> ${SOFTWALK_SOURCE_CONFIG_DIR})
  foreach(sig INT TERM)
    add_test(NAME robot.stop_on_SIG${sig} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot/signal_stop.sh
      $<TARGET_FILE:softwalk-robot> ${SOFTWALK_SOURCE_CONFIG_DIR} ${sig})
    add_test(NAME robot.log_on_SIG${sig} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot/signal_log.sh
      $<TARGET_FILE:softwalk-robot> $<TARGET_FILE:softwalk-log-export> ${SOFTWALK_SOURCE_CONFIG_DIR} ${sig})
  endforeach()
  add_test(NAME robot.telemetry_log COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot/telemetry_log.sh
    $<TARGET_FILE:softwalk-robot> $<TARGET_FILE:softwalk-log-export> ${SOFTWALK_SOURCE_CONFIG_DIR})
  add_test(NAME robot.realtime_required COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot/realtime_required.sh
    $<TARGET_FILE:softwalk-robot> ${SOFTWALK_SOURCE_CONFIG_DIR})
  set_tests_properties(robot.stop_on_SIGINT robot.stop_on_SIGTERM robot.realtime_required PROPERTIES
    TIMEOUT 180)
endif()

# LCM HAL and its bridge (hal/lcm): over memq in one process around a fake backend and
# around the MuJoCo HAL (HRP-4 standing); two processes over tcpq inside a network
# namespace (two_process_tcpq.sh: exits 77, a skip, where unshare -n is not permitted).
if(TARGET softwalk_hal_lcm)
  set(SOFTWALK_LCM_TEST_SOURCES lcm/lcm_hal_test.cpp lcm/lcm_malformed_test.cpp)
  if(TARGET softwalk_hal_mujoco)
    list(APPEND SOFTWALK_LCM_TEST_SOURCES lcm/lcm_mujoco_test.cpp)
  endif()
  add_executable(softwalk_lcm_tests ${SOFTWALK_LCM_TEST_SOURCES})
  target_link_libraries(softwalk_lcm_tests PRIVATE softwalk_hal_lcm GTest::gtest_main softwalk_warnings)
  if(TARGET softwalk_hal_mujoco)
    target_link_libraries(softwalk_lcm_tests PRIVATE softwalk_test_rig)
  endif()
  target_compile_definitions(softwalk_lcm_tests PRIVATE
    SOFTWALK_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
  gtest_discover_tests(softwalk_lcm_tests DISCOVERY_TIMEOUT 60)

  add_executable(softwalk_lcm_two_process lcm/two_process_main.cpp alloc/alloc_counter.cpp)
  target_link_libraries(softwalk_lcm_two_process PRIVATE softwalk_hal_lcm softwalk_warnings)
  add_dependencies(softwalk_lcm_tests softwalk_lcm_two_process)  # one target builds both
  add_test(NAME lcm.two_process_tcpq
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/two_process_tcpq.sh $<TARGET_FILE:softwalk_lcm_two_process>)
  set_tests_properties(lcm.two_process_tcpq PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  # The deployment path: softwalk-robot against softwalk-sim --bridge over tcpq, the gravel
  # walk in real time. Alone on the machine: it is paced by the wall clock.
  if(TARGET softwalk-robot AND TARGET softwalk-sim)
    add_test(NAME lcm.sim_robot_tcpq COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/sim_robot_tcpq.sh
      $<TARGET_FILE:softwalk-sim> $<TARGET_FILE:softwalk-robot> ${SOFTWALK_SOURCE_CONFIG_DIR})
    set_tests_properties(lcm.sim_robot_tcpq PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL ON)
    # The same with pacing.mode state_triggered: every bridge period must get a new command.
    # With the 0.5 s tolerances here too (a shared machine's stalls must not fail CI); the
    # walk with the default ones is measured by hand (hal/lcm/README.md).
    add_test(NAME lcm.sim_robot_tcpq_state_triggered COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/sim_robot_tcpq.sh
      $<TARGET_FILE:softwalk-sim> $<TARGET_FILE:softwalk-robot> ${SOFTWALK_SOURCE_CONFIG_DIR} stand state_triggered)
    set_tests_properties(lcm.sim_robot_tcpq_state_triggered PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL ON
      ENVIRONMENT SOFTWALK_TOLERANCES=relaxed)
  endif()
endif()

# The dependency rules of docs/architecture.md on the source tree (which folder may include
# which, no include cycle), and the executables that must link no MuJoCo.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME arch.dependency_rules
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/arch/check_dependencies.py ${CMAKE_SOURCE_DIR})
add_test(NAME arch.no_mujoco COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/arch/no_mujoco.sh
  $<TARGET_FILE:softwalk-identify> $<TARGET_FILE:softwalk-log-export>)
