# The simulator side. Everything that links MuJoCo is in this folder: the world (MJCF from
# the robot's URDF, terrain, soft soles), its HAL backend, the CAN servo emulator, the
# renderer and softwalk-sim. Three libraries here link no MuJoCo, so that softwalk-robot,
# softwalk-identify and softwalk-log-export need none: the scenario's world keys
# (softwalk_sim_scenario), the telemetry (softwalk_telemetry) and the run library
# (softwalk_run). docs/architecture.md has the graph.
find_package(Threads REQUIRED)

# A scenario with its world: the controller's keys (softwalk_config) plus terrain, pads,
# sensor noise, emulated CAN and fall detection, as plain data.
add_library(softwalk_sim_scenario STATIC scenario/src/scenario.cpp scenario/src/world_options.cpp)
add_library(softwalk::sim_scenario ALIAS softwalk_sim_scenario)
target_include_directories(softwalk_sim_scenario PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/scenario/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_sim_scenario PUBLIC softwalk_config PRIVATE softwalk_warnings)

# Telemetry: channels, messages and their conversions at the bottom; the log writer, the
# validated reader, the CSV export and the live publisher on top of them.
file(GLOB SOFTWALK_TELEMETRY_SOURCES CONFIGURE_DEPENDS telemetry/src/*.cpp)
add_library(softwalk_telemetry STATIC ${SOFTWALK_TELEMETRY_SOURCES})
add_library(softwalk::telemetry ALIAS softwalk_telemetry)
target_include_directories(softwalk_telemetry PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/telemetry/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_telemetry
  PUBLIC softwalk_core softwalk_hal_api softwalk_lcmtypes Threads::Threads
  PRIVATE softwalk_warnings)

# The world (MuJoCo).
file(GLOB SOFTWALK_SIM_SOURCES CONFIGURE_DEPENDS world/src/*.cpp)
add_library(softwalk_sim STATIC ${SOFTWALK_SIM_SOURCES})
add_library(softwalk::sim ALIAS softwalk_sim)
target_include_directories(softwalk_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/world/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_sim
  PUBLIC softwalk_core softwalk_sim_scenario mujoco::mujoco
  PRIVATE urdfdom::urdfdom_model softwalk_warnings)

# The MuJoCo backend of the HAL.
add_subdirectory(mujoco_hal)

# Offscreen rendering of runs (OSMesa on the CPU, PNG frames with lodepng).
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_path(LODEPNG_INCLUDE_DIR lodepng.h REQUIRED)
find_library(LODEPNG_LIBRARY lodepng REQUIRED)
add_library(softwalk_render STATIC renderer.cpp)
target_include_directories(softwalk_render PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  PRIVATE ${LODEPNG_INCLUDE_DIR})
target_link_libraries(softwalk_render PUBLIC mujoco::mujoco
  PRIVATE PkgConfig::OSMESA ${LODEPNG_LIBRARY} softwalk_warnings)
target_compile_definitions(softwalk_render PUBLIC SOFTWALK_HAVE_RENDERER=1)

# The servo side of the CAN protocol on the simulated robot (softwalk-sim --hal can).
add_library(softwalk_can_emulator STATIC servo_emulator.cpp)
target_include_directories(softwalk_can_emulator PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(softwalk_can_emulator
  PUBLIC softwalk_hal_mujoco softwalk_hal_can softwalk_sim_scenario softwalk_core PRIVATE softwalk_warnings)

# The run library (softwalk_run, no MuJoCo) and the simulated backends (softwalk_run_sim).
add_subdirectory(run)

add_executable(softwalk-sim softwalk_sim_main.cpp)
target_link_libraries(softwalk-sim PRIVATE softwalk_run_sim CLI11::CLI11 softwalk_warnings)
target_compile_definitions(softwalk-sim PRIVATE
  SOFTWALK_DEFAULT_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}"
  SOFTWALK_VERSION="${PROJECT_VERSION}" SOFTWALK_GIT_HASH="${SOFTWALK_GIT_HASH}")
