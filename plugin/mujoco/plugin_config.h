// Configuration of the rapr HIL plugin, read the way MuJoCo >= 2.3 plugins read theirs
// (`Config::FromModel`): from the model's <custom> section, optionally overridden by a YAML file.
//
// <custom> entries read (all optional):
//   numeric rapr_period_us           controller/bus period, us (default 500 = 2 kHz)
//   numeric rapr_substeps            mj_step calls per tick (default 1); the model's timestep
//                                    must be period / substeps
//   numeric rapr_velocity_filter_hz  cutoff of the encoder-velocity low-pass (default 400; 0 =
//   none) numeric rapr_latency_cycles      ideal drive: cycles between command and torque (default
//   1) text    rapr_robot_file          robot YAML, relative to the MJCF's folder or absolute
// YAML override file keys: period_us, substeps, velocity_filter_hz, latency_cycles, robot_file.
// The hinges' qpos is the robot joint angle q (the scene generator sets each hinge's `ref` to its
// home angle); an encoder zero offset is the robot file's `encoder_zero_offset_rad` (drives/
// encoder.h), not a plugin setting (the former rapr_qpos_offset_rad is refused).
//
// Precedence: a scenario file (hil/sim) sets period_us, substeps and velocity_filter_hz itself and
// overrides these entries; the session warns on stderr when they disagree.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

namespace rapr::plugin {

struct PluginConfig {
  std::string robot_file;
  int period_us = 500;
  int substeps = 1;
  double velocity_filter_hz = 400;
  int latency_cycles = 1;

  double period_s() const { return period_us * 1e-6; }

  /// What a host (a scenario) sets over the model's entries: fields left at their "unset" value
  /// (0, negative, empty) keep the model's.
  struct Overrides {
    int period_us = 0;
    int substeps = 0;
    double velocity_filter_hz = -1;
    std::string robot_file;  ///< give it absolute: a relative path is taken from model_dir
  };

  /// Parses the model's <custom> entries, then `override_yaml_path` (nullable), then `overrides`
  /// (nullable), and validates the result. Relative robot-file paths of the model are resolved
  /// against `model_dir`. `disagreements` (nullable) gets one line per entry the model or the YAML
  /// sets explicitly that `overrides` replaces with another value.
  /// @return null, with the reason in *error (and an mju_warning), on a bad or inconsistent
  ///         configuration (e.g. timestep != period / substeps, a missing robot file).
  static std::unique_ptr<PluginConfig> FromModel(const mjModel* m, const std::string& model_dir,
                                                 const char* override_yaml_path, std::string* error,
                                                 const Overrides* overrides = nullptr,
                                                 std::vector<std::string>* disagreements = nullptr);
};

}  // namespace rapr::plugin
