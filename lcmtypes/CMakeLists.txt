# LCM message types: C++ headers and a Java jar (for lcm-spy) generated at build time by
# lcm-gen, never committed. One struct per .lcm file, named like the file.
find_program(LCM_GEN lcm-gen REQUIRED)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java REQUIRED)

set(SOFTWALK_LCM_PACKAGE softwalk_lcm)
file(GLOB SOFTWALK_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(cpp_dir ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(java_dir ${CMAKE_CURRENT_BINARY_DIR}/java)

set(cpp_headers)
set(java_sources)
foreach(lcm_file ${SOFTWALK_LCM_FILES})
  get_filename_component(type_name ${lcm_file} NAME_WE)
  set(hpp ${cpp_dir}/${SOFTWALK_LCM_PACKAGE}/${type_name}.hpp)
  set(java ${java_dir}/${SOFTWALK_LCM_PACKAGE}/${type_name}.java)
  add_custom_command(
    OUTPUT ${hpp} ${java}
    COMMAND ${LCM_GEN} --cpp --cpp-hpath ${cpp_dir} --java --jpath ${java_dir} ${lcm_file}
    DEPENDS ${lcm_file}
    COMMENT "lcm-gen ${type_name}")
  list(APPEND cpp_headers ${hpp})
  list(APPEND java_sources ${java})
endforeach()

add_custom_target(softwalk_lcmtypes_gen DEPENDS ${cpp_headers})
add_library(softwalk_lcmtypes INTERFACE)
add_library(softwalk::lcmtypes ALIAS softwalk_lcmtypes)
add_dependencies(softwalk_lcmtypes softwalk_lcmtypes_gen)
target_include_directories(softwalk_lcmtypes SYSTEM INTERFACE
  $<BUILD_INTERFACE:${cpp_dir}> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_lcmtypes INTERFACE PkgConfig::LCM)

# The types jar that lcm-spy needs on its class path.
add_jar(softwalk_lcmtypes_jar SOURCES ${java_sources} INCLUDE_JARS ${LCM_JAR}
  OUTPUT_NAME softwalk_lcmtypes)
set(SOFTWALK_LCMTYPES_JAR ${CMAKE_CURRENT_BINARY_DIR}/softwalk_lcmtypes.jar PARENT_SCOPE)
