# MuJoCo backend of the HAL: the robot simulated in lockstep with the control tick.
file(GLOB SOFTWALK_HAL_MUJOCO_SOURCES CONFIGURE_DEPENDS src/*.cpp)
if(NOT SOFTWALK_HAL_MUJOCO_SOURCES)
  return()
endif()
add_library(softwalk_hal_mujoco STATIC ${SOFTWALK_HAL_MUJOCO_SOURCES})
add_library(softwalk::hal_mujoco ALIAS softwalk_hal_mujoco)
target_include_directories(softwalk_hal_mujoco PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_hal_mujoco
  PUBLIC softwalk::hal_api softwalk_sim mujoco::mujoco
  PRIVATE softwalk_warnings)
