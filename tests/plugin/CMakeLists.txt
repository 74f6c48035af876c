# The MuJoCo plugin and the scenario runner.
add_executable(test_plugin test_plugin.cc)
target_link_libraries(test_plugin PRIVATE rapr::sim rapr::plugin rapr::scene rapr::test_common Catch2::Catch2 rapr::warnings)
target_include_directories(test_plugin PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_plugin PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_plugin EXTRA_ARGS -w NoTests PROPERTIES LABELS "unit")

# Every scenario file, run whole (they are short), with its own assertions: label `scenario`.
file(GLOB RAPR_SCENARIOS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/scenarios/*.yaml)
foreach(sc ${RAPR_SCENARIOS})
  get_filename_component(name ${sc} NAME_WE)
  add_test(NAME scenario.${name}
           COMMAND $<TARGET_FILE:rapr> run ${sc} --quiet --out ${PROJECT_BINARY_DIR}/runs/${name})
  set_tests_properties(scenario.${name} PROPERTIES LABELS "scenario" TIMEOUT 300)
endforeach()

add_test(NAME scenario.interrupted_run_leaves_a_valid_log
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.sh $<TARGET_FILE:rapr>
                 ${PROJECT_SOURCE_DIR}/scenes/scenarios/collab_drift.yaml)
set_tests_properties(scenario.interrupted_run_leaves_a_valid_log PROPERTIES LABELS "scenario" TIMEOUT 120)

add_test(NAME scenario.bad_file_exits_2
         COMMAND sh -c "$<TARGET_FILE:rapr> run ${CMAKE_CURRENT_SOURCE_DIR}/bad_scenario.yaml; test $? -eq 2")
set_tests_properties(scenario.bad_file_exits_2 PROPERTIES LABELS "scenario")

# Real-time pacing runs and reports its figures (behaviour only: no wall-clock threshold).
add_test(NAME scenario.realtime_run_reports_timing
         COMMAND sh -c "mkdir -p ${PROJECT_BINARY_DIR}/runs && $<TARGET_FILE:rapr> run ${PROJECT_SOURCE_DIR}/tests/split/split_short.yaml --realtime --quiet --out ${PROJECT_BINARY_DIR}/runs/realtime > ${PROJECT_BINARY_DIR}/runs/realtime.txt && grep -q 'deadline misses' ${PROJECT_BINARY_DIR}/runs/realtime.txt && grep -q 'wake-up lateness' ${PROJECT_BINARY_DIR}/runs/realtime.txt && grep -q '\"deadline_misses\"' ${PROJECT_BINARY_DIR}/runs/realtime/metrics.json")
set_tests_properties(scenario.realtime_run_reports_timing PROPERTIES LABELS "scenario" TIMEOUT 120)
