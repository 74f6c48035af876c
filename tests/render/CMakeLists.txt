# test_render (label `image`): golden images (home, 90 deg tilt, wall trace of a short run) by
# per-image RMS, geometric probes against the camera maths, error messages; the report in chromium.
add_executable(test_render test_render.cc)
target_link_libraries(test_render PRIVATE rapr::render rapr::sim Catch2::Catch2WithMain rapr::warnings)
target_include_directories(test_render PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_render PRIVATE RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}"
                                               RAPR_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
catch_discover_tests(test_render EXTRA_ARGS -w NoTests PROPERTIES LABELS "image")

if(TARGET rapr)
  set(_R $<TARGET_FILE:rapr>)
  set(_OUT ${CMAKE_CURRENT_BINARY_DIR})
  # No OSMesa: a message naming the package, exit 3, no crash.
  add_test(NAME render.cli.no_osmesa
           COMMAND sh -c "RAPR_OSMESA_LIBRARY=/nonexistent/libOSMesa.so ${_R} render pose --out ${_OUT}/x.png; echo exit=$?")
  set_tests_properties(render.cli.no_osmesa PROPERTIES PASS_REGULAR_EXPRESSION "install Debian's libosmesa6.*exit=3")
  # An unwritable folder: named, exit 2.
  add_test(NAME render.cli.unwritable_folder
           COMMAND sh -c "${_R} render workspace --out /proc/rapr_no_such/dir; echo exit=$?")
  set_tests_properties(render.cli.unwritable_folder PROPERTIES PASS_REGULAR_EXPRESSION "/proc/rapr_no_such/dir: cannot write.*exit=2")
  # An unreachable pose: exit 1 with the IK status.
  add_test(NAME render.cli.unreachable_pose
           COMMAND sh -c "${_R} render pose --position 0 0 2 --out ${_OUT}/y.png; echo exit=$?")
  set_tests_properties(render.cli.unreachable_pose PROPERTIES PASS_REGULAR_EXPRESSION "no inverse-kinematics solution.*exit=1")
  set_tests_properties(render.cli.no_osmesa render.cli.unwritable_folder render.cli.unreachable_pose
                       PROPERTIES LABELS "image")
endif()

# The report of a short wall run opened in headless chromium: every image loaded, none blank, and a
# non-blank screenshot. Skipped (exit 77, with the reason) when chromium cannot run here.
add_executable(png_stat png_stat.cc)
target_link_libraries(png_stat PRIVATE rapr::render rapr::warnings)
if(TARGET rapr)
  add_test(NAME render.report_in_chromium
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_in_chromium.sh $<TARGET_FILE:rapr>
                   $<TARGET_FILE:png_stat> ${CMAKE_CURRENT_BINARY_DIR}/chromium
                   ${CMAKE_CURRENT_SOURCE_DIR}/wall_short.yaml)
  set_tests_properties(render.report_in_chromium PROPERTIES LABELS "image" SKIP_RETURN_CODE 77
                       TIMEOUT 180)
endif()
