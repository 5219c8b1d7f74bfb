# softwalk-robot-setup: a lab's URDF -> a documented robot.yaml, and --check in softwalk-sim
# (docs/robot_setup.md). The analysis is a library so that its tests call it directly.
add_library(softwalk_robot_setup STATIC
  ${CMAKE_CURRENT_LIST_DIR}/robot_setup.cpp
  ${CMAKE_CURRENT_LIST_DIR}/robot_setup_yaml.cpp
  ${CMAKE_CURRENT_LIST_DIR}/robot_setup_check.cpp)
target_include_directories(softwalk_robot_setup PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(softwalk_robot_setup
  PUBLIC softwalk_core softwalk_config
  PRIVATE urdfdom::urdfdom_model yaml-cpp softwalk_warnings)

# Built into build/tools/ so that --check finds build/sim/softwalk-sim as ../sim/softwalk-sim.
add_executable(softwalk-robot-setup ${CMAKE_CURRENT_LIST_DIR}/softwalk_robot_setup_main.cpp)
set_target_properties(softwalk-robot-setup PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
target_compile_definitions(softwalk-robot-setup PRIVATE SOFTWALK_SOURCE_CONFIG_DIR="${SOFTWALK_SOURCE_CONFIG_DIR}")
target_link_libraries(softwalk-robot-setup PRIVATE softwalk_robot_setup CLI11::CLI11 softwalk_warnings)
