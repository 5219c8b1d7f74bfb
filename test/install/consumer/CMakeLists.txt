# A project outside the tree that uses an installed softwalk: found through its CMake
# package only (CMAKE_PREFIX_PATH), nothing from the source or build tree.
cmake_minimum_required(VERSION 3.22)
project(softwalk_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(softwalk 0.1 REQUIRED)
foreach(t softwalk::core softwalk::config softwalk::hal_api softwalk::hal_can)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "the softwalk package does not define ${t}")
  endif()
endforeach()
if(NOT EXISTS "${softwalk_CONFIG_DIR}/robots/hrp4/robot.yaml")
  message(FATAL_ERROR "softwalk_CONFIG_DIR='${softwalk_CONFIG_DIR}' holds no robots/hrp4/robot.yaml")
endif()

add_executable(softwalk_consumer main.cpp)
target_link_libraries(softwalk_consumer PRIVATE softwalk::config softwalk::core softwalk::hal_can)
target_compile_definitions(softwalk_consumer PRIVATE
  SOFTWALK_INSTALLED_CONFIG_DIR="${softwalk_CONFIG_DIR}")

# The simulator component, when asked for (SOFTWALK_CONSUMER_SIM=ON), must link too.
option(SOFTWALK_CONSUMER_SIM "Also link the sim component" OFF)
if(SOFTWALK_CONSUMER_SIM)
  find_package(softwalk REQUIRED COMPONENTS sim)
  add_executable(softwalk_consumer_sim main.cpp)
  target_link_libraries(softwalk_consumer_sim PRIVATE softwalk::config softwalk::core softwalk::hal_can
    softwalk::sim softwalk::hal_mujoco softwalk::hal_lcm softwalk::telemetry softwalk::render)
  target_compile_definitions(softwalk_consumer_sim PRIVATE
    SOFTWALK_INSTALLED_CONFIG_DIR="${softwalk_CONFIG_DIR}" SOFTWALK_CONSUMER_SIM=1)
endif()
