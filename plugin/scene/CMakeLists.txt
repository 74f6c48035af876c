# rapr::scene — the MuJoCo scene generated from the robot description (MJCF for MuJoCo 2.2) and
# small MuJoCo helpers (loading MJCF text, measuring loop-closure violation).
add_library(rapr_scene STATIC scene_generator.cc mjcf_io.cc motion_study.cc)
target_include_directories(rapr_scene PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_scene PUBLIC rapr::robot mujoco::mujoco PRIVATE rapr::warnings)
add_library(rapr::scene ALIAS rapr_scene)
# `rapr scene` (hil/cli/cmd_scene.cc) needs this library.
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::scene)
