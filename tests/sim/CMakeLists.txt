# rapr::sim — the session loop, its observers, the log schema / writer / reader, the encoder offset.
add_executable(test_sim test_log.cc test_session.cc test_faults.cc test_divergence.cc
                        test_realtime.cc)
target_link_libraries(test_sim PRIVATE rapr::sim rapr::test_common Catch2::Catch2WithMain rapr::warnings)
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_sim PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_sim EXTRA_ARGS -w NoTests TEST_PREFIX "sim." PROPERTIES LABELS "unit")

# The fault matrix (hil/cli/cmd_faults.cc): every scenario of scenes/faults, its assertions.
if(TARGET rapr)
  add_test(NAME faults.matrix COMMAND $<TARGET_FILE:rapr> faults ${PROJECT_SOURCE_DIR}/scenes/faults)
  set_tests_properties(faults.matrix PROPERTIES LABELS "faults;scenario" TIMEOUT 300)
  add_test(NAME faults.bad_folder_exits_2
           COMMAND sh -c "$<TARGET_FILE:rapr> faults ${PROJECT_SOURCE_DIR}/no-such-folder; test $? -eq 2")
  set_tests_properties(faults.bad_folder_exits_2 PROPERTIES LABELS "faults;unit")
endif()
