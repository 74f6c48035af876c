#include "plugin/mujoco/rapr_plugin.h"

#include <atomic>
#include <cstring>

struct rapr_plugin {
  std::unique_ptr<rapr::plugin::HilPlugin> impl;
};

namespace {
std::atomic<rapr_plugin*> g_installed{nullptr};

void ControlCallback(const mjModel* m, mjData* d) {
  rapr_plugin* p = g_installed.load(std::memory_order_acquire);
  if (p) p->impl->Compute(m, d);
}

void CopyError(const std::string& msg, char* error, int error_size) {
  if (!error || error_size <= 0) return;
  std::strncpy(error, msg.c_str(), static_cast<size_t>(error_size) - 1);
  error[error_size - 1] = '\0';
}
}  // namespace

namespace rapr::plugin {

HilPlugin* Instance(rapr_plugin* p) { return p ? p->impl.get() : nullptr; }

rapr_plugin* CreateInstalled(const mjModel* m, mjData* d, const PluginConfig& config,
                             const control::ControllerConfig* controller_config,
                             std::string* error) {
  if (g_installed.load()) {
    *error =
        "rapr plugin: another instance is installed in this process (MuJoCo 2.2's mjcb_control is "
        "global); destroy it first";
    return nullptr;
  }
  if (mjcb_control && mjcb_control != ControlCallback) {
    *error = "rapr plugin: mjcb_control is already set by someone else";
    return nullptr;
  }
  auto impl = HilPlugin::Create(m, d, config, controller_config, error);
  if (!impl) return nullptr;
  auto* p = new rapr_plugin{std::move(impl)};
  rapr_plugin* expected = nullptr;
  if (!g_installed.compare_exchange_strong(expected, p)) {
    delete p;
    *error = "rapr plugin: another instance was installed concurrently";
    return nullptr;
  }
  mjcb_control = ControlCallback;
  return p;
}

}  // namespace rapr::plugin

extern "C" {

rapr_plugin* rapr_plugin_create(const mjModel* m, mjData* d, const char* model_dir,
                                const char* config_yaml, char* error, int error_size) {
  std::string err;
  try {
    auto cfg =
        rapr::plugin::PluginConfig::FromModel(m, model_dir ? model_dir : "", config_yaml, &err);
    if (!cfg) {
      CopyError(err, error, error_size);
      return nullptr;
    }
    rapr_plugin* p = rapr::plugin::CreateInstalled(m, d, *cfg, nullptr, &err);
    if (!p) CopyError(err, error, error_size);
    return p;
  } catch (const std::exception& e) {
    CopyError(std::string("rapr plugin: ") + e.what(), error, error_size);
    return nullptr;
  }
}

void rapr_plugin_step(rapr_plugin* p, const mjModel* m, mjData* d) {
  if (p) mj_step(m, d);
}

void rapr_plugin_reset(rapr_plugin* p, const mjModel* m, mjData* d) {
  if (p) p->impl->Reset(m, d);
}

unsigned long long rapr_plugin_ticks(const rapr_plugin* p) { return p ? p->impl->ticks() : 0; }

void rapr_plugin_last_torque(const rapr_plugin* p, double tau_Nm[9]) {
  if (!p) return;
  const auto& r = p->impl->last_tick();
  for (int k = 0; k < 9; ++k) tau_Nm[k] = r.tau_cmd_Nm[k];
}

void rapr_plugin_destroy(rapr_plugin* p) {
  if (!p) return;
  rapr_plugin* expected = p;
  if (g_installed.compare_exchange_strong(expected, nullptr)) mjcb_control = nullptr;
  delete p;
}

}  // extern "C"
