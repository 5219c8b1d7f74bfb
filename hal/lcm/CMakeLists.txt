# LCM backend of the HAL and its bridge: the controller's host and the process that owns
# the hardware (or the simulator) exchange commands and states over LCM (README.md here).
add_library(softwalk_hal_lcm STATIC src/lcm_hal.cpp src/lcm_bridge.cpp src/lcm_wire.cpp)
add_library(softwalk::hal_lcm ALIAS softwalk_hal_lcm)
target_include_directories(softwalk_hal_lcm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_hal_lcm
  PUBLIC softwalk::hal_api softwalk_lcmtypes PkgConfig::LCM
  PRIVATE softwalk_warnings)
