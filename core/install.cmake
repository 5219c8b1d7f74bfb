# `cmake --install`: libraries, headers, executables, scripts, the robot and scenario data
# and an exported CMake package, so that another project can
#
#   find_package(softwalk REQUIRED)                  # softwalk::core, ::yaml, ::config, ::hal_api, ::can_protocol, ::hal_can
#   find_package(softwalk REQUIRED COMPONENTS sim)   # also ::sim_scenario, ::sim, ::hal_mujoco, ::hal_lcm, ::telemetry,
#                                                    #      ::run, ::run_sim, ::render, ::lcmtypes
#
# Included once at the end of the top-level CMakeLists.txt, when every target exists.
# Two export sets so that a consumer of the controller alone needs neither MuJoCo nor LCM.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SOFTWALK_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/softwalk)
set(SOFTWALK_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/softwalk)

set(softwalk_core_export_targets)
foreach(t softwalk_hal_api softwalk_core softwalk_yaml softwalk_config softwalk_can_protocol softwalk_hal_can)
  if(TARGET ${t})
    list(APPEND softwalk_core_export_targets ${t})
  endif()
endforeach()
set(softwalk_sim_export_targets)
foreach(t softwalk_lcmtypes softwalk_hal_lcm softwalk_sim_scenario softwalk_sim softwalk_hal_mujoco softwalk_telemetry
    softwalk_can_emulator softwalk_run softwalk_run_sim softwalk_render)
  if(TARGET ${t})
    list(APPEND softwalk_sim_export_targets ${t})
  endif()
endforeach()

foreach(t ${softwalk_core_export_targets} ${softwalk_sim_export_targets})
  # Imported as softwalk::core etc., the names the build tree's aliases already use.
  string(REGEX REPLACE "^softwalk_" "" export_name ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${export_name})

  # A static library's PRIVATE links are exported as $<LINK_ONLY:...> because the final link
  # needs them. softwalk_warnings carries compile options only and nothing to link, so the
  # entry is dropped: the export neither references it nor hands our -W flags to consumers.
  get_target_property(iface_libs ${t} INTERFACE_LINK_LIBRARIES)
  if(iface_libs)
    list(REMOVE_ITEM iface_libs "$<LINK_ONLY:softwalk_warnings>" softwalk_warnings)
    set_property(TARGET ${t} PROPERTY INTERFACE_LINK_LIBRARIES "${iface_libs}")
  endif()
  # Libraries of a sanitizer build call the sanitizer's runtime and share inline code (Eigen's
  # allocator) with their users: a consumer must be built and linked with the same
  # sanitizers (only the installed package needs this; in the tree add_*_options do it).
  if(SOFTWALK_SANITIZE)
    set_property(TARGET ${t} APPEND PROPERTY INTERFACE_COMPILE_OPTIONS
      $<INSTALL_INTERFACE:-fsanitize=${SOFTWALK_SANITIZE}>)
    set_property(TARGET ${t} APPEND PROPERTY INTERFACE_LINK_OPTIONS
      $<INSTALL_INTERFACE:-fsanitize=${SOFTWALK_SANITIZE}>)
  endif()
endforeach()

# The renderer and emulator headers live flat in sim/ and are included by bare name.
foreach(t softwalk_render softwalk_can_emulator)
  if(TARGET ${t})
    target_include_directories(${t} PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/softwalk/sim>)
  endif()
endforeach()

install(TARGETS ${softwalk_core_export_targets} EXPORT softwalkTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT softwalkTargets NAMESPACE softwalk:: DESTINATION ${SOFTWALK_INSTALL_CMAKEDIR})

if(softwalk_sim_export_targets)
  set(SOFTWALK_HAVE_SIM_EXPORT ON)
  install(TARGETS ${softwalk_sim_export_targets} EXPORT softwalkSimTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT softwalkSimTargets NAMESPACE softwalk:: DESTINATION ${SOFTWALK_INSTALL_CMAKEDIR})
else()
  set(SOFTWALK_HAVE_SIM_EXPORT OFF)
endif()

# Headers. Each include/ tree is laid out as it is included (softwalk/..., softwalk/hal/...).
foreach(dir core/include core/yaml/include hal/include hal/can/include hal/lcm/include sim/scenario/include
    sim/telemetry/include sim/world/include sim/mujoco_hal/include sim/run/include)
  if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/${dir})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
      FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
  endif()
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/sim/renderer.hpp ${PROJECT_SOURCE_DIR}/sim/servo_emulator.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/softwalk/sim)
# lcm-gen's headers (softwalk_lcm/*.hpp) and the types jar lcm-spy loads.
install(DIRECTORY ${PROJECT_BINARY_DIR}/lcmtypes/cpp/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp")
if(TARGET softwalk_lcmtypes_jar)
  install_jar(softwalk_lcmtypes_jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
endif()

# Executables, and the scripts beside them: softwalk-plot runs softwalk-log-export and
# softwalk_plot.py from its own directory.
foreach(exe softwalk-sim softwalk-log-export softwalk-identify softwalk-bench)
  if(TARGET ${exe})
    install(TARGETS ${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()
install(PROGRAMS ${PROJECT_SOURCE_DIR}/tools/softwalk-plot ${PROJECT_SOURCE_DIR}/tools/lcm-spy
  DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/tools/softwalk_plot.py DESTINATION ${CMAKE_INSTALL_BINDIR})

# Robot descriptions and scenarios (robot.yaml names its URDF relative to itself).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${SOFTWALK_INSTALL_DATADIR}/config)

# The package files. softwalk_CONFIG_DIR points consumers at the installed data.
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/softwalkConfig.cmake.in
  ${PROJECT_BINARY_DIR}/softwalkConfig.cmake
  INSTALL_DESTINATION ${SOFTWALK_INSTALL_CMAKEDIR}
  PATH_VARS SOFTWALK_INSTALL_DATADIR)
# 0.x: minor versions may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/softwalkConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/softwalkConfig.cmake ${PROJECT_BINARY_DIR}/softwalkConfigVersion.cmake
  DESTINATION ${SOFTWALK_INSTALL_CMAKEDIR})
