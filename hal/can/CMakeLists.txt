# Servo protocol codec on classic CAN (PROTOCOL.md beside this file is its specification).
# Pure C++: no sockets, no Eigen, so the host HAL and the servo emulator share it.
add_library(softwalk_can_protocol STATIC src/protocol.cpp)
add_library(softwalk::can_protocol ALIAS softwalk_can_protocol)
target_include_directories(softwalk_can_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_can_protocol PRIVATE softwalk_warnings)

# The SocketCAN backend of the HAL (host side of the protocol): frame links over any
# descriptor carrying struct can_frame records, the bus map, the HAL.
add_library(softwalk_hal_can STATIC src/frame_link.cpp src/bus_map.cpp src/can_hal.cpp
  src/servo_settings.cpp)
add_library(softwalk::hal_can ALIAS softwalk_hal_can)
target_include_directories(softwalk_hal_can PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# The bus map reuses the configuration reader's file:line:key errors.
target_link_libraries(softwalk_hal_can PUBLIC softwalk_can_protocol softwalk::hal_api softwalk_core
  PRIVATE softwalk_yaml softwalk_warnings)
