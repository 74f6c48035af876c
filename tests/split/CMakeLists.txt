# tests/split: the split HIL (rapr plant / rapr controller). One Catch2 binary; the multi-process
# cases spawn the `rapr` executable. Labels: unit (in-process pair, log comparison), dds (two
# processes over Cyclone DDS on loopback), vcan (two processes over vcan0..2 in the QEMU guest).
if(NOT TARGET rapr_split OR NOT TARGET rapr)
  return()
endif()
add_executable(test_split test_split.cc test_extmaster.cc)
target_link_libraries(test_split PRIVATE rapr::split Catch2::Catch2 rapr::warnings)
target_compile_definitions(test_split PRIVATE RAPR_EXE="$<TARGET_FILE:rapr>"
                                              RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_split rapr)
catch_discover_tests(test_split EXTRA_ARGS -w NoTests TEST_SPEC "~[dds]~[vcan]" TEST_PREFIX "split." PROPERTIES LABELS "unit")
if(RAPR_WITH_DDS)
  catch_discover_tests(test_split EXTRA_ARGS -w NoTests TEST_SPEC "[dds]" TEST_PREFIX "split.dds." PROPERTIES LABELS "dds"
                       ENVIRONMENT "CYCLONEDDS_URI=file://${RAPR_DDS_LOOPBACK_XML}" RUN_SERIAL TRUE)
endif()
# One QEMU boot runs every [vcan] case (plant and controller as two processes over vcan0..vcan2).
add_test(NAME split.vcan.guest
         COMMAND ${PROJECT_SOURCE_DIR}/hil/vcan-guest/run --work-dir ${CMAKE_BINARY_DIR}/vcan-guest
                 --include $<TARGET_FILE:test_split> --include $<TARGET_FILE:rapr>
                 --include ${PROJECT_SOURCE_DIR}/tests/split/split_short.yaml
                 --include ${PROJECT_SOURCE_DIR}/scenes/rapr9.xml
                 --include ${PROJECT_SOURCE_DIR}/scenes/robot/rapr9.yaml
                 -- $<TARGET_FILE:test_split> "[vcan]" --durations yes)
set_tests_properties(split.vcan.guest PROPERTIES LABELS "vcan" SKIP_RETURN_CODE 77 TIMEOUT 600)
# An external CANopen master that is not ours (tests/extmaster/ext_master.py: python3-can on
# SocketCAN) against `rapr plant --clock sync|wall` over vcan0..2 in the QEMU guest.
add_test(NAME split.vcan.extmaster
         COMMAND ${PROJECT_SOURCE_DIR}/tests/extmaster/run_vcan.sh $<TARGET_FILE:rapr>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/vcan-guest)
set_tests_properties(split.vcan.extmaster PROPERTIES LABELS "vcan" SKIP_RETURN_CODE 77 TIMEOUT 900)
