# The HAL interface (what core is written against), the safety filter around every
# backend, and the hardware backends. The MuJoCo backend is under sim/ with the world it
# steps: nothing here links MuJoCo.
add_library(softwalk_hal_api STATIC src/hal_strings.cpp src/safety_filter.cpp)
add_library(softwalk::hal_api ALIAS softwalk_hal_api)
target_include_directories(softwalk_hal_api PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(softwalk_hal_api PUBLIC Eigen3::Eigen PRIVATE softwalk_warnings)

add_subdirectory(can)
add_subdirectory(lcm)
