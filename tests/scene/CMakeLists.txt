# test_scene: the generated MuJoCo scene (plugin/scene) against its committed file, MuJoCo 2.2 and the
# robot model (FK, closure violation under a 2g motion).
add_executable(test_scene test_scene.cc)
target_link_libraries(test_scene PRIVATE rapr::scene rapr::control Catch2::Catch2WithMain rapr::warnings)
target_compile_definitions(test_scene PRIVATE RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_scene EXTRA_ARGS -w NoTests PROPERTIES LABELS "unit")

# `rapr scene`: the committed scene is up to date; a different file is reported; a bad robot file is named.
if(TARGET rapr)
  add_test(NAME scene.cli.check_committed COMMAND rapr scene --check)
  add_test(NAME scene.cli.check_detects_difference
           COMMAND rapr scene --check --out ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
  set_tests_properties(scene.cli.check_detects_difference PROPERTIES
                       PASS_REGULAR_EXPRESSION "differs from the generator's output")
  add_test(NAME scene.cli.bad_robot_file
           COMMAND rapr scene --robot ${CMAKE_CURRENT_SOURCE_DIR}/test_scene.cc --out ${CMAKE_CURRENT_BINARY_DIR}/bad.xml)
  set_tests_properties(scene.cli.bad_robot_file PROPERTIES
                       PASS_REGULAR_EXPRESSION "rapr: [^\n]*tests/scene/test_scene.cc[^\n]*(malformed YAML|expected a YAML mapping)")
  set_tests_properties(scene.cli.check_committed scene.cli.check_detects_difference
                       scene.cli.bad_robot_file PROPERTIES LABELS "unit")
endif()
