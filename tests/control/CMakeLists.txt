# tests/control: one Catch2 binary for rapr::control (impedance law, torque distribution, controller
# tick, closed-loop passivity) and the allocation counter of tests/common.
add_executable(test_control test_main.cc test_alloc_counter.cc test_impedance.cc test_controller.cc
                            test_closed_loop.cc test_degraded.cc)
target_link_libraries(test_control PRIVATE rapr::control rapr::robot rapr::test_common Catch2::Catch2
                                           rapr::warnings)
target_compile_definitions(test_control PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_control EXTRA_ARGS -w NoTests TEST_PREFIX "control." PROPERTIES LABELS "unit")
