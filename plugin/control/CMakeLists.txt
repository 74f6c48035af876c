# rapr::control — impedance law (17)/(21), torque distribution (18), modes and saturation. Eigen only.
add_library(rapr_control STATIC impedance.cc torque_distribution.cc controller.cc
                                acceleration_capability.cc)
target_link_libraries(rapr_control PUBLIC rapr::robot PRIVATE rapr::warnings)
add_library(rapr::control ALIAS rapr_control)
