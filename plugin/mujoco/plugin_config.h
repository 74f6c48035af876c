// Configuration of the rapr HIL plugin, read the way MuJoCo >= 2.3 plugins read theirs
// (`Config::FromModel`): from the model's <custom> section, optionally overridden by a YAML file.
//
// <custom> entries read (all optional):
//   numeric rapr_period_us          controller/bus period, us (default 500 = 2 kHz)
//   numeric rapr_substeps           mj_step calls per tick (default 1); timestep must be
//   period/substeps numeric rapr_velocity_filter_hz cutoff of the encoder-velocity low-pass
//   (default 400; 0 = none) numeric rapr_latency_cycles     ideal drive: cycles between command and
//   torque (default 1) numeric rapr_qpos_offset_rad    9 values: robot joint angle q = qpos +
//   offset (default 0) text    rapr_robot_file         robot YAML, relative to the MJCF's folder or
//   absolute
// YAML override file keys: period_us, substeps, velocity_filter_hz, latency_cycles, robot_file.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

namespace rapr::plugin {

struct PluginConfig {
  std::string robot_file;
  int period_us = 500;
  int substeps = 1;
  double velocity_filter_hz = 400;
  int latency_cycles = 1;
  std::array<double, 9> qpos_offset_rad{};

  double period_s() const { return period_us * 1e-6; }

  /// Parses the model's <custom> entries and then `override_yaml_path` (nullable).
  /// Relative robot-file paths are resolved against `model_dir`.
  /// @return null, with the reason in *error (and an mju_warning), on a bad or inconsistent
  ///         configuration (e.g. timestep != period / substeps, a missing robot file).
  static std::unique_ptr<PluginConfig> FromModel(const mjModel* m, const std::string& model_dir,
                                                 const char* override_yaml_path,
                                                 std::string* error);
};

}  // namespace rapr::plugin
