# test_render (label `image`): golden images (home, 90 deg tilt, wall trace of a short run) by
# per-image RMS, geometric probes against the camera maths, error messages; the report in chromium.
add_executable(test_render test_render.cc)
target_link_libraries(test_render PRIVATE rapr::render rapr::sim Catch2::Catch2WithMain rapr::warnings)
target_include_directories(test_render PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_render PRIVATE RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}"
                                               RAPR_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
catch_discover_tests(test_render PROPERTIES LABELS "image")

if(TARGET rapr)
  set(_R $<TARGET_FILE:rapr>)
  set(_OUT ${CMAKE_CURRENT_BINARY_DIR})
  # No OSMesa: a message naming the package, exit 3, no crash.
  add_test(NAME render.cli.no_osmesa
           COMMAND sh -c "RAPR_OSMESA_LIBRARY=/nonexistent/libOSMesa.so ${_R} render pose --out ${_OUT}/x.png; test $? -eq 3")
  set_tests_properties(render.cli.no_osmesa PROPERTIES PASS_REGULAR_EXPRESSION "install Debian's libosmesa6")
  # An unwritable folder: named, exit 2.
  add_test(NAME render.cli.unwritable_folder
           COMMAND sh -c "${_R} render workspace --out /proc/rapr_no_such/dir; test $? -eq 2")
  set_tests_properties(render.cli.unwritable_folder PROPERTIES PASS_REGULAR_EXPRESSION "/proc/rapr_no_such/dir: cannot write")
  # An unreachable pose: exit 1 with the IK status.
  add_test(NAME render.cli.unreachable_pose
           COMMAND sh -c "${_R} render pose --position 0 0 2 --out ${_OUT}/y.png; test $? -eq 1")
  set_tests_properties(render.cli.unreachable_pose PROPERTIES PASS_REGULAR_EXPRESSION "no inverse-kinematics solution")
  set_tests_properties(render.cli.no_osmesa render.cli.unwritable_folder render.cli.unreachable_pose
                       PROPERTIES LABELS "image")
endif()
