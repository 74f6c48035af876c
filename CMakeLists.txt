cmake_minimum_required(VERSION 3.25)
project(rapr_bench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(RAPR_BUILD_TESTS "Build the Catch2 test binaries" ON)
option(RAPR_WITH_DDS "Build the Cyclone DDS transport" ON)
# The libFuzzer targets (hil/fuzz) in this build; needs clang and -fsanitize=fuzzer-no-link in the
# compile flags (scripts/sanitize.sh configures build-asan that way).
option(RAPR_BUILD_FUZZERS "Build the libFuzzer targets of hil/fuzz (clang only)" OFF)

# ---- Dependencies: Debian 12 packages only (scripts/setup.sh installs them) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(mujoco REQUIRED)
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)
if(RAPR_WITH_DDS)
  find_package(CycloneDDS REQUIRED)
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# OSMesa: the renderer's headers (the library itself is loaded at run time: hil/render).
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# Warnings for our own targets.
add_library(rapr_warnings INTERFACE)
target_compile_options(rapr_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter
                                              $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
add_library(rapr::warnings ALIAS rapr_warnings)

# Where the source tree's data lives (robot file, scenes), for tools and tests.
set(RAPR_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
get_filename_component(RAPR_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared ABSOLUTE)

if(RAPR_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(CTest)
  include(Catch)
  enable_testing()
endif()

add_subdirectory(plugin)
add_subdirectory(drives)
add_subdirectory(hil)
add_subdirectory(scenes)
if(RAPR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(RAPR_BUILD_FUZZERS)
  add_subdirectory(hil/fuzz)
endif()
