# MuJoCo backend of the HAL: the robot of the generated world simulated in lockstep with the
# control tick, and the scenario -> HAL options mapping.
add_library(softwalk_hal_mujoco STATIC src/mujoco_hal.cpp src/mujoco_scenario.cpp)
add_library(softwalk::hal_mujoco ALIAS softwalk_hal_mujoco)
target_include_directories(softwalk_hal_mujoco PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_hal_mujoco
  PUBLIC softwalk::hal_api softwalk_sim softwalk_sim_scenario mujoco::mujoco
  PRIVATE softwalk_warnings)
