# tests/cli: the `rapr` binary against bad input, crashes and a long run.
#  - cli.bad.NAME (label unit): one case of bad_input.table each, through run_case.sh (exit code,
#    message naming the file/key/line, never a signal, never a hang).
#  - test_cli (label unit): crash safety of the log (kill -9 of a forked RunScenario, torn rows).
#  - cli.crash_and_full_disk (label scenario): kill -9 of `rapr run`, `rapr metrics`, a full disk.
#  - cli.metrics_agree (label scenario): `rapr metrics` recomputes a run's metrics from its log.
#  - cli.soak (label soak): 10 simulated minutes, resident memory flat, closure bounded.
if(NOT TARGET rapr)
  return()
endif()
add_executable(test_cli test_crash.cc)
target_link_libraries(test_cli PRIVATE rapr::sim Catch2::Catch2WithMain rapr::warnings)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_cli PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_cli EXTRA_ARGS -w NoTests TEST_PREFIX "cli." PROPERTIES LABELS "unit")

set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bad_input.table)
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/bad_input.table _cases)
foreach(line IN LISTS _cases)
  if(line MATCHES "^[ \t]*#" OR line MATCHES "^[ \t]*$")
    continue()
  endif()
  string(REPLACE "|" ";" _f "${line}")
  list(LENGTH _f _n)
  if(NOT _n EQUAL 5)
    message(FATAL_ERROR "tests/cli/bad_input.table: 5 columns expected: ${line}")
  endif()
  list(GET _f 0 _name)
  list(GET _f 1 _exit)
  list(GET _f 2 _regex)
  list(GET _f 3 _stdin)
  list(GET _f 4 _args)
  string(STRIP "${_name}" _name)
  string(STRIP "${_exit}" _exit)
  string(STRIP "${_regex}" _regex)
  string(STRIP "${_stdin}" _stdin)
  string(STRIP "${_args}" _args)
  separate_arguments(_args UNIX_COMMAND "${_args}")
  add_test(NAME cli.bad.${_name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_case.sh $<TARGET_FILE:rapr>
                   ${CMAKE_CURRENT_SOURCE_DIR}/inputs ${_exit} ${_regex} ${_stdin} ${_args})
  set_tests_properties(cli.bad.${_name} PROPERTIES LABELS "unit" TIMEOUT 180)
endforeach()

add_test(NAME cli.crash_and_full_disk
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/crash_test.sh $<TARGET_FILE:rapr>
                 ${PROJECT_SOURCE_DIR}/scenes/scenarios/collab_drift.yaml)
set_tests_properties(cli.crash_and_full_disk PROPERTIES LABELS "scenario" TIMEOUT 300)

add_test(NAME cli.soak
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:rapr>
                 ${CMAKE_CURRENT_SOURCE_DIR}/soak_hold.yaml)
set_tests_properties(cli.soak PROPERTIES LABELS "soak" TIMEOUT 1200)

add_test(NAME cli.metrics_agree
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/metrics_agree.sh $<TARGET_FILE:rapr> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.metrics_agree PROPERTIES LABELS "scenario" TIMEOUT 300)
