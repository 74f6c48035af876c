# rapr::plugin — the MuJoCo HIL plugin (librapr_plugin.so): C ABI in rapr_plugin.h, C++ in hil_plugin.h.
add_library(rapr_plugin SHARED plugin_config.cc hil_plugin.cc rapr_plugin.cc)
target_link_libraries(rapr_plugin PUBLIC rapr::tick rapr::control rapr::drives_api mujoco::mujoco
                                  PRIVATE yaml-cpp rapr::warnings)
add_library(rapr::plugin ALIAS rapr_plugin)
