# tests/conform: the conformance suite with the tester and the node on two endpoints of a bus.
# Labels: unit (step markers, link errors), conformance (the whole suite over the in-process
# transport, node in a second thread; `rapr conform --bus inproc:`), dds (`rapr node` and `rapr
# conform` as two processes over Cyclone DDS on loopback), vcan (`rapr node` and
# `rapr conform` as two processes over socketcan:vcan0 with CAN FD, in the QEMU guest; SKIPPED with
# the reason when the guest cannot boot).
if(NOT TARGET rapr_bus)
  return()
endif()
add_executable(test_conform test_conform.cc)
target_link_libraries(test_conform PRIVATE rapr::drives_tools rapr::bus Catch2::Catch2 rapr::warnings)
target_include_directories(test_conform PRIVATE ${PROJECT_SOURCE_DIR})
catch_discover_tests(test_conform EXTRA_ARGS -w NoTests TEST_SPEC "~[conformance]" TEST_PREFIX "conform." PROPERTIES LABELS "unit")
add_test(NAME conform.suite_over_inproc_transport COMMAND test_conform "[conformance]")
set_tests_properties(conform.suite_over_inproc_transport PROPERTIES LABELS "conformance")
if(TARGET rapr)
  add_test(NAME conform.cli.bus_inproc COMMAND $<TARGET_FILE:rapr> conform --bus inproc:conform --node 7)
  set_tests_properties(conform.cli.bus_inproc PROPERTIES LABELS "conformance"
    PASS_REGULAR_EXPRESSION "checks passed.*bus: inproc:conform, node 7 \\(in a second thread\\).*conformance: PASS")
  # No node on the bus: a clear error within the handshake time, exit 1, never a hang.
  add_test(NAME conform.cli.node_inproc_rejected
           COMMAND sh -c "$<TARGET_FILE:rapr> node --bus inproc:x 2>&1 | grep -q 'exists only inside one process' && { $<TARGET_FILE:rapr> node --bus inproc:x; test $? -eq 2; }")
  add_test(NAME conform.cli.bad_spec_exits_2
           COMMAND sh -c "$<TARGET_FILE:rapr> conform --bus carrier-pigeon:x 2>&1 | grep -q 'carrier-pigeon' && { $<TARGET_FILE:rapr> conform --bus carrier-pigeon:x; test $? -eq 2; }")
  add_test(NAME conform.cli.bad_bus_exits_3
           COMMAND sh -c "$<TARGET_FILE:rapr> conform --bus socketcan:vcan0 2>&1 | grep -q 'vcan0'; test $? -eq 0 && { $<TARGET_FILE:rapr> conform --bus socketcan:vcan0; test $? -eq 3; }")
  set_tests_properties(conform.cli.node_inproc_rejected conform.cli.bad_spec_exits_2 conform.cli.bad_bus_exits_3 PROPERTIES LABELS "unit")
  # Two processes over Cyclone DDS on loopback (own domain and partition).
  if(RAPR_WITH_DDS)
    add_test(NAME conform.dds.two_processes
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/two_process_conform.sh $<TARGET_FILE:rapr>
                     "dds:conform?domain=7&partition=conform-ctest" 5)
    set_tests_properties(conform.dds.two_processes PROPERTIES LABELS "dds" TIMEOUT 300 RUN_SERIAL TRUE
                         ENVIRONMENT "CYCLONEDDS_URI=file://${RAPR_DDS_LOOPBACK_XML}")
  endif()
  # Two processes over vcan0 with CAN FD, in one guest boot.
  add_test(NAME conform.vcan.guest
           COMMAND ${PROJECT_SOURCE_DIR}/hil/vcan-guest/run --work-dir ${CMAKE_BINARY_DIR}/vcan-guest
                   --vcan 1 --include $<TARGET_FILE:rapr>
                   --include ${CMAKE_CURRENT_SOURCE_DIR}/vcan_conform.sh
                   -- /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/vcan_conform.sh $<TARGET_FILE:rapr>)
  set_tests_properties(conform.vcan.guest PROPERTIES LABELS "vcan" SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
