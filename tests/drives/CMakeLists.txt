# Catch2 tests of drives/ (one binary).
add_executable(drives_tests
  main.cc test_canopen.cc test_cia402.cc test_fast_math.cc test_ideal_imperfections.cc test_node.cc
  test_system.cc test_tools.cc test_degraded.cc)
target_link_libraries(drives_tests PRIVATE rapr::drives_tools rapr::tick Catch2::Catch2 rapr::warnings)
target_compile_definitions(drives_tests PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_source_files_properties(main.cc PROPERTIES COMPILE_OPTIONS "-Wno-mismatched-new-delete")
target_compile_definitions(drives_tests PRIVATE RAPR_DRIVES_DIR="${PROJECT_SOURCE_DIR}/drives")
catch_discover_tests(drives_tests EXTRA_ARGS -w NoTests PROPERTIES LABELS "unit")
# The conformance suite (hidden from the unit run): in the test binary and through `rapr conform`.
add_test(NAME drives_conformance COMMAND drives_tests "[conformance]")
set_tests_properties(drives_conformance PROPERTIES LABELS "conformance")
if(TARGET rapr)
  add_test(NAME rapr_conform COMMAND rapr conform)
  set_tests_properties(rapr_conform PROPERTIES LABELS "conformance")
endif()
# With the MuJoCo plugin built: the HIL tick with the ideal drive vs the CANopen drives.
if(TARGET rapr_plugin)
  target_sources(drives_tests PRIVATE test_hil.cc)
  target_link_libraries(drives_tests PRIVATE rapr::plugin)
endif()
if(TARGET rapr)
  # Bad input and a failing check give the documented exit codes.
  add_test(NAME rapr_conform_wrong_identity_exits_1
           COMMAND sh -c "$<TARGET_FILE:rapr> conform --failures --expect-product 0x1 >/dev/null; test $? -eq 1")
  add_test(NAME rapr_conform_bad_option_exits_2
           COMMAND sh -c "$<TARGET_FILE:rapr> conform --expect-product zz 2>&1 | grep -q 'expect-product' && { $<TARGET_FILE:rapr> conform --expect-product zz; test $? -eq 2; }")
  add_test(NAME rapr_eds_matches_committed
           COMMAND sh -c "$<TARGET_FILE:rapr> eds | cmp - ${PROJECT_SOURCE_DIR}/drives/sgd7s-emulated.eds")
  add_test(NAME rapr_eds_unwritable_exits_2
           COMMAND sh -c "$<TARGET_FILE:rapr> eds -o /nonexistent-dir/x.eds; test $? -eq 2")
  set_tests_properties(rapr_conform_wrong_identity_exits_1 rapr_conform_bad_option_exits_2
                       rapr_eds_matches_committed rapr_eds_unwritable_exits_2 PROPERTIES LABELS "unit")
endif()
# A driver of the CANopen HIL cycle for callgrind (issue 13; tests/drives/callgrind_cycle.sh): not
# a test, but its digest run is one (the driver must boot and stay healthy).
add_executable(drives_cycle_driver cycle_driver.cc)
target_link_libraries(drives_cycle_driver PRIVATE rapr::tick rapr::warnings)
target_compile_definitions(drives_cycle_driver PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME drives_cycle_driver_healthy COMMAND drives_cycle_driver 2000)
set_tests_properties(drives_cycle_driver_healthy PROPERTIES LABELS "unit")  # exit 1 unless healthy
