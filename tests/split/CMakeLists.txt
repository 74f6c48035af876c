# tests/split: the split HIL (rapr plant / rapr controller), its fault injection (test_split_faults.cc:
# fault scenarios split vs in-process). One Catch2 binary; the multi-process
# cases spawn the `rapr` executable. Labels: unit (in-process pair, log comparison), dds (two
# processes over Cyclone DDS on loopback), vcan (two processes over vcan0..2 in the QEMU guest).
if(NOT TARGET rapr_split OR NOT TARGET rapr)
  return()
endif()
add_executable(test_split test_split.cc test_extmaster.cc test_split_faults.cc)
target_link_libraries(test_split PRIVATE rapr::split rapr::test_common Catch2::Catch2 rapr::warnings)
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
                 --include ${PROJECT_SOURCE_DIR}/scenes/faults/drive_overcurrent.yaml
                 --include ${PROJECT_SOURCE_DIR}/scenes/faults/frame_loss_burst.yaml
                 -- $<TARGET_FILE:test_split> "[vcan]" --durations yes)
set_tests_properties(split.vcan.guest PROPERTIES LABELS "vcan" SKIP_RETURN_CODE 77 TIMEOUT 600)
# An external CANopen master that is not ours (tests/extmaster/ext_master.py: python3-can on
# SocketCAN) against `rapr plant --clock sync|wall` over vcan0..2 in the QEMU guest.
add_test(NAME split.vcan.extmaster
         COMMAND ${PROJECT_SOURCE_DIR}/tests/extmaster/run_vcan.sh $<TARGET_FILE:rapr>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/vcan-guest)
set_tests_properties(split.vcan.extmaster PROPERTIES LABELS "vcan" SKIP_RETURN_CODE 77 TIMEOUT 900)
# The classic PDO profile in the bus timing model, and `rapr plant` option misuse (exit 2).
add_test(NAME split.cli.bus_timing_classic_profile
         COMMAND sh -c "out=$($<TARGET_FILE:rapr> bus timing --pdo-profile classic); rc=$?; echo \"$out\"; test $rc -eq 1 && echo \"$out\" | grep -q 'leg0 .* 4 .* 8 .*745.000 .*149.0%  NO' && $<TARGET_FILE:rapr> bus timing --pdo-profile classic --period-us 1000 | grep -q '745.000 .*74.5%  yes'")
add_test(NAME split.cli.plant_option_misuse_exits_2
         COMMAND sh -c "$<TARGET_FILE:rapr> plant --pdo-profile classic ${PROJECT_SOURCE_DIR}/tests/extmaster/hold.yaml; test $? -eq 2 && { $<TARGET_FILE:rapr> plant --clock bogus ${PROJECT_SOURCE_DIR}/tests/extmaster/hold.yaml; test $? -eq 2; } && { $<TARGET_FILE:rapr> split replay ${PROJECT_SOURCE_DIR}/tests/extmaster/hold.yaml /nonexistent/commands.csv 2>&1 | grep -q 'cannot be read'; }")
# `rapr faults --split`: two scenarios split (threads over in-process buses) and compared with the
# in-process run: the table's summary line says both are equal.
add_test(NAME split.cli.faults_split_inproc
         COMMAND sh -c "$<TARGET_FILE:rapr> faults --split inproc --only bus_off_leg --only drive_power_loss | grep -q '^2 of 2 fault scenarios equal split over inproc'")
set_tests_properties(split.cli.bus_timing_classic_profile split.cli.plant_option_misuse_exits_2
                     split.cli.faults_split_inproc PROPERTIES LABELS "unit")
