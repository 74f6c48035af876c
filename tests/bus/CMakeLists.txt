# tests/bus: one Catch2 binary for rapr::bus. Labels: unit (host), dds (Cyclone DDS on loopback),
# vcan (SocketCAN over vcan inside the QEMU guest; skipped with the reason when the guest cannot boot).
set(_src test_main.cc alloc_counter.cc transport_checks.cc test_can_timing.cc test_inproc.cc
         test_socketcan.cc test_alloc.cc test_split.cc test_bus_config.cc
         test_fault_transport.cc)
if(RAPR_WITH_DDS)
  list(APPEND _src test_dds.cc)
endif()
add_executable(test_bus ${_src})
target_compile_definitions(test_bus PRIVATE RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_bus PRIVATE rapr::bus Catch2::Catch2 rapr::warnings)

catch_discover_tests(test_bus EXTRA_ARGS -w NoTests TEST_SPEC "~[dds]~[vcan]~[guest]" TEST_PREFIX "bus." PROPERTIES LABELS "unit")
if(RAPR_WITH_DDS)
  catch_discover_tests(test_bus EXTRA_ARGS -w NoTests TEST_SPEC "[dds]" TEST_PREFIX "bus.dds." PROPERTIES LABELS "dds"
                       ENVIRONMENT "CYCLONEDDS_URI=file://${RAPR_DDS_LOOPBACK_XML}" RUN_SERIAL TRUE)
endif()

# The real SocketCAN tests: one QEMU boot runs every [vcan] case and the can-utils interop checks.
add_test(NAME bus.vcan.guest
         COMMAND ${PROJECT_SOURCE_DIR}/hil/vcan-guest/run --work-dir ${CMAKE_BINARY_DIR}/vcan-guest
                 --include $<TARGET_FILE:test_bus> --include ${PROJECT_SOURCE_DIR}/hil/vcan-guest/vcan_checks.sh
                 -- /bin/sh ${PROJECT_SOURCE_DIR}/hil/vcan-guest/vcan_checks.sh $<TARGET_FILE:test_bus>)
set_tests_properties(bus.vcan.guest PROPERTIES LABELS "vcan" SKIP_RETURN_CODE 77 TIMEOUT 600)

# The `rapr bus timing` command (hil/cli/cmd_bus.cc): the default topology fits, one bus for nine does not.
if(TARGET rapr)
  add_test(NAME bus.cli.timing_default COMMAND $<TARGET_FILE:rapr> bus timing)
  set_tests_properties(bus.cli.timing_default PROPERTIES LABELS "unit"
    PASS_REGULAR_EXPRESSION "leg2 +3 +55\\.000 +16 +58\\.125 +12 +53\\.125 +388\\.750 +500\\.0 +77\\.8%  yes.*all buses fit")
  add_test(NAME bus.cli.timing_single_bus COMMAND $<TARGET_FILE:rapr> bus timing --topology single)
  set_tests_properties(bus.cli.timing_single_bus PROPERTIES LABELS "unit" WILL_FAIL TRUE)  # exit 1: does not fit
  add_test(NAME bus.cli.timing_classic_rejected COMMAND $<TARGET_FILE:rapr> bus timing --classic)
  set_tests_properties(bus.cli.timing_classic_rejected PROPERTIES LABELS "unit"
    PASS_REGULAR_EXPRESSION "bus 'leg0' is classic CAN: RPDO of 15 bytes does not fit in 8 bytes")
endif()

# `rapr bus timing --config`: the committed topologies fit / do not fit; a bad file is exit 2.
add_test(NAME bus.cli.timing_config_default_fits
         COMMAND $<TARGET_FILE:rapr> bus timing --config ${PROJECT_SOURCE_DIR}/scenes/buses/default.yaml --rpdo full)
add_test(NAME bus.cli.timing_config_single_does_not_fit
         COMMAND sh -c "$<TARGET_FILE:rapr> bus timing --config ${PROJECT_SOURCE_DIR}/scenes/buses/single.yaml --rpdo full; test $? -eq 1")
add_test(NAME bus.cli.split_bad_bus_config_exits_2
         COMMAND sh -c "printf 'buses: 3\\n' > ${CMAKE_CURRENT_BINARY_DIR}/bad_buses.yaml; $<TARGET_FILE:rapr> plant --buses ${CMAKE_CURRENT_BINARY_DIR}/bad_buses.yaml ${PROJECT_SOURCE_DIR}/tests/split/split_short.yaml; test $? -eq 2")
set_tests_properties(bus.cli.timing_config_default_fits bus.cli.timing_config_single_does_not_fit
                     bus.cli.split_bad_bus_config_exits_2 PROPERTIES LABELS "unit")
