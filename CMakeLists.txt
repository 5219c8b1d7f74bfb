cmake_minimum_required(VERSION 3.22)
project(softwalk VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the controller's timing figures only mean something optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SOFTWALK_BUILD_TESTS "Build the gtest suite" ON)
option(SOFTWALK_BUILD_BENCHMARKS "Build softwalk-bench (Google Benchmark)" ON)
option(SOFTWALK_WERROR "Treat warnings as errors" OFF)
# Sanitizer builds (tools/check.sh --sanitize): every target of ours instrumented. Errors
# abort the process (no recovery), so a report fails the test that hit it.
set(SOFTWALK_SANITIZE "" CACHE STRING
  "Sanitizers for every target, as for -fsanitize= (address,undefined or thread); empty: none")
if(SOFTWALK_SANITIZE)
  add_compile_options(-fsanitize=${SOFTWALK_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SOFTWALK_SANITIZE})
endif()
# libFuzzer builds (tools/fuzz/build.sh): every target of ours gets libFuzzer's coverage
# instrumentation and tools/fuzz builds the fuzzers. Clang only; use with SOFTWALK_SANITIZE.
option(SOFTWALK_FUZZ "Build the libFuzzer targets of tools/fuzz (Clang)" OFF)
if(SOFTWALK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SOFTWALK_FUZZ needs Clang (CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Warnings for our own targets only (third-party headers are included as SYSTEM).
add_library(softwalk_warnings INTERFACE)
target_compile_options(softwalk_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Wunused -Woverloaded-virtual
  $<$<BOOL:${SOFTWALK_WERROR}>:-Werror>)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)          # ships no version file
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(mujoco REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_package(Java 11 REQUIRED COMPONENTS Development)
include(UseJava)

# The commit the binaries were built from, recorded in every log's metadata.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  OUTPUT_VARIABLE SOFTWALK_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SOFTWALK_GIT_HASH)
  set(SOFTWALK_GIT_HASH "unknown")
endif()

# Where the build finds the repository's data (robots, scenarios) by default.
set(SOFTWALK_SOURCE_CONFIG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/config")

if(SOFTWALK_BUILD_TESTS)
  enable_testing()  # before the subdirectories, some of which register tests
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

add_subdirectory(lcmtypes)
add_subdirectory(hal)
add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(tools)

if(SOFTWALK_BUILD_TESTS)
  add_subdirectory(test)
endif()

# cmake --install: the core, the HAL, the tools, the data and an exported CMake package
# (find_package(softwalk) then link softwalk::core).
include(core/install.cmake)
