# softwalk-identify: offline identification of T_p and the sole stiffness (NLopt), and the
# library its tests call. Reads logs with the validating reader (softwalk_telemetry).

# NLopt installs two NLoptConfig.cmake (C and C++); pick the C++ one deliberately and link
# only it (PLATFORM.md).
if(NOT TARGET NLopt::nlopt_cxx)
  find_package(NLopt CONFIG REQUIRED NAMES NLopt
    HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)
endif()
if(NOT TARGET NLopt::nlopt_cxx)
  message(FATAL_ERROR "softwalk-identify needs NLopt's C++ package (NLopt::nlopt_cxx, libnlopt-cxx-dev); "
    "NLopt_DIR=${NLopt_DIR} gave the C one: set NLopt_DIR to .../cmake/nlopt_cxx")
endif()

add_library(softwalk_identify STATIC ${CMAKE_CURRENT_LIST_DIR}/identification.cpp
  ${CMAKE_CURRENT_LIST_DIR}/identification_log.cpp)
target_include_directories(softwalk_identify PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(softwalk_identify
  PUBLIC softwalk_core
  PRIVATE softwalk_telemetry NLopt::nlopt_cxx yaml-cpp softwalk_warnings)

add_executable(softwalk-identify ${CMAKE_CURRENT_LIST_DIR}/softwalk_identify_main.cpp)
target_link_libraries(softwalk-identify PRIVATE softwalk_identify CLI11::CLI11 softwalk_warnings)
