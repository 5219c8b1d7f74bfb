# The simulated world (MJCF generated from the robot's URDF: floating base, servos,
# sensors, soles, terrain) and the sim harness executable.
file(GLOB SOFTWALK_SIM_SOURCES CONFIGURE_DEPENDS world/*.cpp)
if(NOT SOFTWALK_SIM_SOURCES)
  return()
endif()
add_library(softwalk_sim STATIC ${SOFTWALK_SIM_SOURCES})
target_include_directories(softwalk_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_sim
  PUBLIC softwalk_core mujoco::mujoco
  PRIVATE urdfdom::urdfdom_model softwalk_warnings)

# The simulator's LCM log writer and the validating log reader (tools use it too).
if(TARGET softwalk_hal_mujoco)
  find_package(Threads REQUIRED)
  add_library(softwalk_telemetry STATIC telemetry_log.cpp telemetry_publisher.cpp)
  target_include_directories(softwalk_telemetry PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
  target_link_libraries(softwalk_telemetry
    PUBLIC softwalk_core softwalk_hal_mujoco softwalk_lcmtypes Threads::Threads
    PRIVATE softwalk_warnings)
  target_compile_definitions(softwalk_telemetry PUBLIC SOFTWALK_HAVE_TELEMETRY_LOG=1)
endif()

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
if(TARGET softwalk_hal_mujoco AND TARGET softwalk_hal_can)
  add_library(softwalk_can_emulator STATIC servo_emulator.cpp)
  target_include_directories(softwalk_can_emulator PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
  target_link_libraries(softwalk_can_emulator
    PUBLIC softwalk_hal_mujoco softwalk_hal_can softwalk_core PRIVATE softwalk_warnings)
endif()

if(TARGET softwalk_hal_mujoco)
  add_executable(softwalk-sim softwalk_sim_main.cpp summary.cpp)
  target_link_libraries(softwalk-sim PRIVATE softwalk_sim softwalk_hal_mujoco softwalk_config
    softwalk_core softwalk_telemetry softwalk_render softwalk_can_emulator CLI11::CLI11
    softwalk_hal_lcm softwalk_warnings)
  target_compile_definitions(softwalk-sim PRIVATE
    SOFTWALK_DEFAULT_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}"
    SOFTWALK_VERSION="${PROJECT_VERSION}" SOFTWALK_GIT_HASH="${SOFTWALK_GIT_HASH}")
endif()
