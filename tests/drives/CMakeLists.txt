# Catch2 tests of drives/ (one binary).
add_executable(drives_tests
  main.cc test_canopen.cc test_cia402.cc test_node.cc test_system.cc test_tools.cc)
target_link_libraries(drives_tests PRIVATE rapr::drives Catch2::Catch2 rapr::warnings)
set_source_files_properties(main.cc PROPERTIES COMPILE_OPTIONS "-Wno-mismatched-new-delete")
target_compile_definitions(drives_tests PRIVATE RAPR_DRIVES_DIR="${PROJECT_SOURCE_DIR}/drives")
catch_discover_tests(drives_tests PROPERTIES LABELS "unit")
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
  target_compile_definitions(drives_tests PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
