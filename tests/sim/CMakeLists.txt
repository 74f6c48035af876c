# rapr::sim — the session loop, its observers, the log schema / writer / reader, the encoder offset.
add_executable(test_sim test_log.cc test_session.cc)
target_link_libraries(test_sim PRIVATE rapr::sim rapr::test_common Catch2::Catch2WithMain rapr::warnings)
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_sim PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_sim EXTRA_ARGS -w NoTests TEST_PREFIX "sim." PROPERTIES LABELS "unit")
