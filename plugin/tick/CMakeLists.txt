# rapr::tick — the controller side of the 2 kHz tick (encoder counts -> controller -> joint torque).
# No MuJoCo: linked by the MuJoCo plugin and by the split `rapr controller` alike.
add_library(rapr_tick STATIC controller_side.cc drive_config.cc)
target_link_libraries(rapr_tick PUBLIC rapr::control rapr::drives PRIVATE rapr::warnings)
add_library(rapr::tick ALIAS rapr_tick)
