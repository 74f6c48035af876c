# test_scene: the generated MuJoCo scene (plugin/scene) against its committed file, MuJoCo 2.2 and the
# robot model (FK, closure violation under a 2g motion).
add_executable(test_scene test_scene.cc)
target_link_libraries(test_scene PRIVATE rapr::scene rapr::control Catch2::Catch2WithMain rapr::warnings)
target_compile_definitions(test_scene PRIVATE RAPR_SOURCE_DIR_STR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_scene PROPERTIES LABELS "unit")
