# rapr::fit — the identification library on Ceres 2.1: least squares (analytic linear cost blocks,
# robust loss, bounds, covariance), identifiability, the dynamics regressor, log preprocessing.
add_library(rapr_fit STATIC least_squares.cc dynamics_regressor.cc dynamics_fit.cc kinematics_fit.cc)
target_include_directories(rapr_fit PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rapr_fit PUBLIC rapr::robot Ceres::ceres Eigen3::Eigen PRIVATE rapr::warnings)
add_library(rapr::fit ALIAS rapr_fit)
set_property(GLOBAL APPEND PROPERTY RAPR_CLI_LIBS rapr::fit)
