# rapr::robot — the robot description (YAML), kinematics, Jacobians, dynamics and workspace criteria.
# Plain Eigen, no MuJoCo.
add_library(rapr_robot STATIC robot_description.cc kinematics.cc dynamics.cc sincos.cc
                              workspace.cc workspace_scan.cc)
target_include_directories(rapr_robot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_robot PUBLIC Eigen3::Eigen PRIVATE yaml-cpp rapr::warnings)
add_library(rapr::robot ALIAS rapr_robot)
