# The libFuzzer targets of rapr-bench: fuzz_drive (drives/fuzz: CANopen decoders, SDO server, 402
# machine, master), fuzz_robot_yaml, fuzz_scenario_yaml, fuzz_bus_config, fuzz_model_json,
# fuzz_log_reader. Two ways to build them, both clang-14 with ASan + UBSan (every report fatal):
#
# 1. Inside the main project (what scripts/sanitize.sh and scripts/fuzz.sh do): one build folder,
#    build-asan, whose libraries and tests are compiled with
#    -fsanitize=address,undefined,fuzzer-no-link; the root CMakeLists adds this folder when
#    RAPR_BUILD_FUZZERS=ON. The same instrumented libraries then serve the ASan test suite and the
#    fuzzers (the coverage hooks are weak no-ops in a binary linked without libFuzzer).
# 2. As a project of its own that builds only the libraries the targets need:
#      cmake -S hil/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(rapr_fuzz LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(RAPR_FUZZ_FLAGS "-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-sanitize=vptr,function -fno-omit-frame-pointer -g -O1")
  set(CMAKE_C_FLAGS "${CMAKE_C_FLAGS} ${RAPR_FUZZ_FLAGS} -fsanitize=fuzzer-no-link")
  set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} ${RAPR_FUZZ_FLAGS} -fsanitize=fuzzer-no-link -D_GLIBCXX_ASSERTIONS")
  set(CMAKE_SHARED_LINKER_FLAGS "${CMAKE_SHARED_LINKER_FLAGS} -fsanitize=address,undefined")
  set(RAPR_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  get_filename_component(RAPR_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
  add_subdirectory(${RAPR_ROOT} rapr EXCLUDE_FROM_ALL)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
else()
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RAPR_BUILD_FUZZERS needs clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++-14")
  endif()
  set(RAPR_ROOT ${PROJECT_SOURCE_DIR})
endif()

function(rapr_fuzzer name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${RAPR_ROOT})
  target_compile_definitions(${name} PRIVATE RAPR_SOURCE_DIR="${RAPR_ROOT}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

rapr_fuzzer(fuzz_drive ${RAPR_ROOT}/drives/fuzz/fuzz_drive.cc)
target_link_libraries(fuzz_drive PRIVATE rapr::drives)
rapr_fuzzer(fuzz_robot_yaml ${RAPR_ROOT}/hil/fuzz/fuzz_robot_yaml.cc)
target_link_libraries(fuzz_robot_yaml PRIVATE rapr::robot)
rapr_fuzzer(fuzz_scenario_yaml ${RAPR_ROOT}/hil/fuzz/fuzz_scenario_yaml.cc)
target_link_libraries(fuzz_scenario_yaml PRIVATE rapr::sim)
rapr_fuzzer(fuzz_bus_config ${RAPR_ROOT}/hil/fuzz/fuzz_bus_config.cc)
target_link_libraries(fuzz_bus_config PRIVATE rapr::bus)
rapr_fuzzer(fuzz_log_reader ${RAPR_ROOT}/hil/fuzz/fuzz_log_reader.cc)
target_link_libraries(fuzz_log_reader PRIVATE rapr::sim)
rapr_fuzzer(fuzz_model_json ${RAPR_ROOT}/hil/fuzz/fuzz_model_json.cc
            ${RAPR_ROOT}/hil/cli/command_registry.cc)
target_compile_definitions(fuzz_model_json PRIVATE RAPR_SOURCE_DIR_STR="${RAPR_ROOT}")
target_link_libraries(fuzz_model_json PRIVATE rapr::robot rapr::control CLI11::CLI11
                                              nlohmann_json::nlohmann_json)
