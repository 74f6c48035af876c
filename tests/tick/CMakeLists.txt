# rapr::tick — the controller side's helpers (the encoder monitor's Cholesky factor and parity test).
add_executable(test_tick test_tick.cc)
target_link_libraries(test_tick PRIVATE rapr::tick rapr::test_common Catch2::Catch2WithMain rapr::warnings)
target_include_directories(test_tick PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_tick PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_tick EXTRA_ARGS -w NoTests TEST_PREFIX "tick." PROPERTIES LABELS "unit")
