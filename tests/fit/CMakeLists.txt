# tests/fit: rapr::fit (least squares on Ceres, identifiability, the dynamics regressor against the
# robot model, fitting a synthetic log back, bad logs) and `rapr fit` / `rapr excite`. Label `fit`.
add_executable(test_fit test_least_squares.cc test_regressor.cc test_dynamics_fit.cc test_cli_fit.cc
                        test_excite.cc test_kinematics_fit.cc)
target_link_libraries(test_fit PRIVATE rapr::fit rapr::sim rapr::robot rapr::test_common Catch2::Catch2WithMain
                                       nlohmann_json::nlohmann_json rapr::warnings)
target_compile_definitions(test_fit PRIVATE RAPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RAPR_EXE="$<TARGET_FILE:rapr>")
add_dependencies(test_fit rapr)
catch_discover_tests(test_fit EXTRA_ARGS -w NoTests TEST_PREFIX "fit." PROPERTIES LABELS "fit;unit")
# The MuJoCo as-built identification (two runs + the fit, ~30 s): label fit and scenario.
add_test(NAME fit.mujoco_asbuilt COMMAND test_fit "[mujoco]")
set_tests_properties(fit.mujoco_asbuilt PROPERTIES LABELS "fit;scenario" TIMEOUT 600)
