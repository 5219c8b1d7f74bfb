# softwalk-robot: the controller against a HAL backend in real time (config/runner/).

# Real-time plumbing (mlockall, SCHED_FIFO, affinity, the absolute-time pacer, stop
# signals): a library of its own so that its tests need neither the controller nor MuJoCo.
add_library(softwalk_robot_rt STATIC realtime.cpp)
target_include_directories(softwalk_robot_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(softwalk_robot_rt PRIVATE softwalk_warnings)

# The runner needs the MuJoCo backend until the lcm and can backends exist (hal_factory.cpp).
if(NOT TARGET softwalk_hal_mujoco)
  return()
endif()

# The runner config reuses the scenario loader's validating YAML reader (core/src/config).
add_executable(softwalk-robot softwalk_robot_main.cpp runner_config.cpp hal_factory.cpp
  mujoco_backend.cpp can_backend.cpp lcm_backend.cpp)
target_include_directories(softwalk-robot PRIVATE ${PROJECT_SOURCE_DIR}/core/src/config)
target_compile_definitions(softwalk-robot PRIVATE
  SOFTWALK_VERSION="${PROJECT_VERSION}" SOFTWALK_GIT_HASH="${SOFTWALK_GIT_HASH}")
target_link_libraries(softwalk-robot PRIVATE softwalk_robot_rt softwalk_hal_mujoco softwalk_hal_can softwalk_hal_lcm softwalk_telemetry softwalk_sim
  softwalk_config softwalk_core yaml-cpp CLI11::CLI11 softwalk_warnings)

include(GNUInstallDirs)
install(TARGETS softwalk-robot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
