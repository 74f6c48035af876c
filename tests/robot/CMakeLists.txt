# tests/robot: one Catch2 binary for rapr::robot (description, kinematics, Jacobians, dynamics,
# singularities) and the `rapr model|workspace|accel` command line on top of it.
add_executable(test_robot test_main.cc test_description.cc test_kinematics.cc test_dynamics.cc
                          test_cli.cc test_workspace_assembly_mode.cc test_sincos.cc)
target_link_libraries(test_robot PRIVATE rapr::robot rapr::control rapr::test_common
                                         nlohmann_json::nlohmann_json Catch2::Catch2 rapr::warnings)
target_compile_definitions(test_robot PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              RAPR_SHARED_DIR="${RAPR_SHARED_DIR}"
                                              RAPR_EXE="$<TARGET_FILE:rapr>")
add_dependencies(test_robot rapr)

# Everything but the copy-equality check, which needs ../shared (see below).
catch_discover_tests(test_robot EXTRA_ARGS -w NoTests TEST_SPEC "~[shared]" TEST_PREFIX "robot." PROPERTIES LABELS "unit")

# scenes/robot/rapr9.yaml must equal ../shared/robot/rapr9.yaml when ../shared exists. Without it the
# test is registered but DISABLED (ctest lists it as "Not Run (Disabled)"), never silently passed.
add_test(NAME robot.scene_copy_equals_shared COMMAND test_robot "[shared]")
set_tests_properties(robot.scene_copy_equals_shared PROPERTIES LABELS "unit")
if(NOT EXISTS ${RAPR_SHARED_DIR}/robot/rapr9.yaml)
  message(STATUS "tests/robot: ${RAPR_SHARED_DIR}/robot/rapr9.yaml absent; the copy check is disabled")
  set_tests_properties(robot.scene_copy_equals_shared PROPERTIES DISABLED TRUE)
endif()
