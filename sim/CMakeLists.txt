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

if(TARGET softwalk_hal_mujoco)
  add_executable(softwalk-sim softwalk_sim_main.cpp summary.cpp)
  target_link_libraries(softwalk-sim PRIVATE softwalk_sim softwalk_hal_mujoco softwalk_config
    softwalk_core CLI11::CLI11 softwalk_warnings)
  target_compile_definitions(softwalk-sim PRIVATE
    SOFTWALK_DEFAULT_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
endif()
