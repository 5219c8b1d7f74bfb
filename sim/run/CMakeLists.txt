# The run library: the controller against a HAL backend (lifecycle, tick, fall test,
# metrics, summary, the hardware backends). No MuJoCo: softwalk-robot links it alone when
# built without its simulated desk-test backend.
add_library(softwalk_run STATIC src/backend.cpp src/control_loop.cpp src/episode.cpp src/summary.cpp
  src/can_report.cpp src/hardware_backends.cpp)
add_library(softwalk::run ALIAS softwalk_run)
target_include_directories(softwalk_run PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_run
  PUBLIC softwalk_core softwalk_config softwalk_sim_scenario softwalk_hal_api softwalk_telemetry
         softwalk_hal_can softwalk_hal_lcm softwalk_lcmtypes
  PRIVATE softwalk_warnings)
# The build recorded in every log's metadata.
target_compile_definitions(softwalk_run PRIVATE
  SOFTWALK_VERSION="${PROJECT_VERSION}" SOFTWALK_GIT_HASH="${SOFTWALK_GIT_HASH}")

# The simulated backends (mujoco, can over socketpairs to emulated servos, lcm to the
# simulator as its bridge), the fault verdict and the simulator-as-bridge mode (MuJoCo).
# runScenario() is softwalk-sim's work as a function (episodes, the fault campaign, the log,
# live telemetry and rendering).
add_library(softwalk_run_sim STATIC src/sim_backends.cpp src/sim_episode.cpp src/push_schedule.cpp src/plant_changes.cpp)
add_library(softwalk::run_sim ALIAS softwalk_run_sim)
target_link_libraries(softwalk_run_sim
  PUBLIC softwalk_run softwalk_hal_mujoco softwalk_can_emulator
  PRIVATE softwalk_render softwalk_warnings)
