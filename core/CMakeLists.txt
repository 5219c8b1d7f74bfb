# softwalk_core: the controller. C++ and Eigen in the tick; urdfdom only to build the
# kinematic model at init. No MuJoCo, no LCM, no sockets.
file(GLOB SOFTWALK_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(softwalk_core STATIC ${SOFTWALK_CORE_SOURCES})
add_library(softwalk::core ALIAS softwalk_core)
target_include_directories(softwalk_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_core
  PUBLIC Eigen3::Eigen softwalk::hal_api
  PRIVATE urdfdom::urdfdom_model softwalk_warnings)

# softwalk_yaml: the validating YAML reader every configuration file goes through (robot,
# scenario, CAN bus map, runner file): one-line "<file>:<line>: <key>: expected ..." errors.
add_library(softwalk_yaml STATIC yaml/src/yaml_reader.cpp)
add_library(softwalk::yaml ALIAS softwalk_yaml)
target_include_directories(softwalk_yaml PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/yaml/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_yaml PUBLIC yaml-cpp PRIVATE softwalk_warnings)

# softwalk_config: the robot YAML and a scenario's controller keys, loaded and validated
# once at init (the world's keys are the simulator's: sim/scenario).
file(GLOB SOFTWALK_CONFIG_SOURCES CONFIGURE_DEPENDS src/config/*.cpp)
add_library(softwalk_config STATIC ${SOFTWALK_CONFIG_SOURCES})
add_library(softwalk::config ALIAS softwalk_config)
target_link_libraries(softwalk_config PUBLIC softwalk_core softwalk_yaml PRIVATE softwalk_warnings)
