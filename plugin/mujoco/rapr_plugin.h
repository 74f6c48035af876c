/* The rapr HIL plugin's C ABI (librapr_plugin.so), for any MuJoCo 2.2 host.
 *
 *   rapr_plugin* p = rapr_plugin_create(m, d, "scenes", NULL, err, sizeof err);
 *   while (...) mj_step(m, d);          // the plugin ticks inside mj_step via mjcb_control
 *   rapr_plugin_destroy(p);
 *
 * MuJoCo 2.2 has one global mjcb_control, so one plugin instance per process: a second
 * rapr_plugin_create fails with a message until the first is destroyed. All functions are safe to
 * call with a null plugin (they do nothing / return null). */
#ifndef RAPR_PLUGIN_MUJOCO_RAPR_PLUGIN_H_
#define RAPR_PLUGIN_MUJOCO_RAPR_PLUGIN_H_

#include <mujoco/mujoco.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rapr_plugin rapr_plugin;

/** Creates the plugin for model m / data d and installs it as mjcb_control.
 *  @param model_dir   folder that relative paths in the model's <custom> entries refer to
 *  @param config_yaml optional YAML override file (NULL for none)
 *  @return NULL with a message in error[0..error_size) on bad configuration or a second instance.
 */
rapr_plugin* rapr_plugin_create(const mjModel* m, mjData* d, const char* model_dir,
                                const char* config_yaml, char* error, int error_size);

/** One mj_step (the plugin ticks inside it when due). */
void rapr_plugin_step(rapr_plugin* p, const mjModel* m, mjData* d);

/** Resets the plugin (drives, filters, tick counter); call after mj_resetData. */
void rapr_plugin_reset(rapr_plugin* p, const mjModel* m, mjData* d);

/** Ticks run so far. */
unsigned long long rapr_plugin_ticks(const rapr_plugin* p);

/** Copies the last tick's commanded joint torques (9, N m, joint side) into tau_Nm. */
void rapr_plugin_last_torque(const rapr_plugin* p, double tau_Nm[9]);

/** Uninstalls the callback and frees the plugin. */
void rapr_plugin_destroy(rapr_plugin* p);

#ifdef __cplusplus
}
#endif

#ifdef __cplusplus
#include <memory>
#include <string>

#include "plugin/mujoco/hil_plugin.h"

namespace rapr::plugin {
/** C++ access to the instance behind a handle (null for a null handle). */
HilPlugin* Instance(rapr_plugin* p);
/** Creates and installs with an explicit controller configuration (C++ hosts). */
rapr_plugin* CreateInstalled(const mjModel* m, mjData* d, const PluginConfig& config,
                             const control::ControllerConfig* controller_config,
                             std::string* error);
}  // namespace rapr::plugin
#endif

#endif  // RAPR_PLUGIN_MUJOCO_RAPR_PLUGIN_H_
