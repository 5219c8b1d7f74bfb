# softwalk-robot: the controller against a HAL backend in real time (config/runner/).

# Real-time plumbing (mlockall, SCHED_FIFO, affinity, the absolute-time pacer, stop
# signals): a library of its own so that its tests need neither the controller nor MuJoCo.
add_library(softwalk_robot_rt STATIC realtime.cpp)
target_include_directories(softwalk_robot_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(softwalk_robot_rt PRIVATE softwalk_warnings)

# The runner: its config and backend choice here, everything else from the run library.
# SOFTWALK_ROBOT_MUJOCO=OFF builds it without the simulated desk-test backend (hal.kind
# mujoco), so that the control PC's binary links no MuJoCo.
option(SOFTWALK_ROBOT_MUJOCO "softwalk-robot with the MuJoCo desk-test backend" ON)
add_executable(softwalk-robot softwalk_robot_main.cpp runner.cpp runner_config.cpp hal_factory.cpp)
target_compile_definitions(softwalk-robot PRIVATE
  SOFTWALK_VERSION="${PROJECT_VERSION}" SOFTWALK_GIT_HASH="${SOFTWALK_GIT_HASH}"
  SOFTWALK_ROBOT_HAS_MUJOCO=$<BOOL:${SOFTWALK_ROBOT_MUJOCO}>)
target_link_libraries(softwalk-robot PRIVATE softwalk_robot_rt softwalk_run CLI11::CLI11 softwalk_warnings)
if(SOFTWALK_ROBOT_MUJOCO)
  target_link_libraries(softwalk-robot PRIVATE softwalk_run_sim)
endif()

include(GNUInstallDirs)
install(TARGETS softwalk-robot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
