# Servo protocol codec on classic CAN (PROTOCOL.md beside this file is its specification).
# Pure C++: no sockets, no Eigen, so the host HAL and the servo emulator share it.
add_library(softwalk_can_protocol STATIC src/protocol.cpp)
add_library(softwalk::can_protocol ALIAS softwalk_can_protocol)
target_include_directories(softwalk_can_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_can_protocol PRIVATE softwalk_warnings)
