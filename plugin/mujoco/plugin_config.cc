#include "plugin/mujoco/plugin_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

namespace rapr::plugin {
namespace {

bool Numeric(const mjModel* m, const char* name, int n, double* out) {
  int id = mj_name2id(m, mjOBJ_NUMERIC, name);
  if (id < 0) return false;
  if (m->numeric_size[id] < n) return false;
  for (int k = 0; k < n; ++k) out[k] = m->numeric_data[m->numeric_adr[id] + k];
  return true;
}

bool Text(const mjModel* m, const char* name, std::string* out) {
  int id = mj_name2id(m, mjOBJ_TEXT, name);
  if (id < 0) return false;
  *out = std::string(m->text_data + m->text_adr[id]);
  return true;
}

std::unique_ptr<PluginConfig> Bad(std::string* error, const std::string& why) {
  *error = "rapr plugin config: " + why;
  mju_warning(error->c_str());
  return nullptr;
}

}  // namespace

std::unique_ptr<PluginConfig> PluginConfig::FromModel(const mjModel* m,
                                                      const std::string& model_dir,
                                                      const char* override_yaml_path,
                                                      std::string* error, const Overrides* ov,
                                                      std::vector<std::string>* disagreements) {
  auto c = std::make_unique<PluginConfig>();
  double v;
  bool has_period = false, has_substeps = false, has_filter = false;
  if (Numeric(m, "rapr_period_us", 1, &v)) {
    c->period_us = static_cast<int>(std::lround(v));
    has_period = true;
  }
  if (Numeric(m, "rapr_substeps", 1, &v)) {
    c->substeps = static_cast<int>(std::lround(v));
    has_substeps = true;
  }
  if (Numeric(m, "rapr_velocity_filter_hz", 1, &v)) {
    c->velocity_filter_hz = v;
    has_filter = true;
  }
  if (Numeric(m, "rapr_latency_cycles", 1, &v))
    c->latency_cycles = static_cast<int>(std::lround(v));
  if (mj_name2id(m, mjOBJ_NUMERIC, "rapr_qpos_offset_rad") >= 0)
    return Bad(error,
               "custom numeric rapr_qpos_offset_rad is no longer read: qpos is the joint angle "
               "(set the hinge's ref); an encoder zero offset is the robot file's "
               "encoder_zero_offset_rad");
  Text(m, "rapr_robot_file", &c->robot_file);
  if (override_yaml_path && *override_yaml_path) {
    try {
      YAML::Node y = YAML::LoadFile(override_yaml_path);
      for (const auto& kv : y) {
        std::string k = kv.first.as<std::string>();
        if (k == "period_us") {
          c->period_us = kv.second.as<int>();
          has_period = true;
        } else if (k == "substeps") {
          c->substeps = kv.second.as<int>();
          has_substeps = true;
        } else if (k == "velocity_filter_hz") {
          c->velocity_filter_hz = kv.second.as<double>();
          has_filter = true;
        } else if (k == "latency_cycles")
          c->latency_cycles = kv.second.as<int>();
        else if (k == "robot_file")
          c->robot_file = kv.second.as<std::string>();
        else
          return Bad(error, std::string(override_yaml_path) + ": unknown key '" + k + "'");
      }
    } catch (const YAML::Exception& e) {
      return Bad(error, std::string(override_yaml_path) + ":" + std::to_string(e.mark.line + 1) +
                            ": " + e.msg);
    }
  }
  if (ov) {
    auto note = [&](bool explicit_value, bool differs, const std::string& what) {
      if (explicit_value && differs && disagreements) disagreements->push_back(what);
    };
    if (ov->period_us > 0) {
      note(has_period, ov->period_us != c->period_us,
           "period_us " + std::to_string(ov->period_us) + " replaces the model's " +
               std::to_string(c->period_us));
      c->period_us = ov->period_us;
    }
    if (ov->substeps > 0) {
      note(has_substeps, ov->substeps != c->substeps,
           "substeps " + std::to_string(ov->substeps) + " replaces the model's " +
               std::to_string(c->substeps));
      c->substeps = ov->substeps;
    }
    if (ov->velocity_filter_hz >= 0) {
      note(has_filter, ov->velocity_filter_hz != c->velocity_filter_hz,
           "velocity_filter_hz " + std::to_string(ov->velocity_filter_hz) +
               " replaces the model's " + std::to_string(c->velocity_filter_hz));
      c->velocity_filter_hz = ov->velocity_filter_hz;
    }
    if (!ov->robot_file.empty()) c->robot_file = ov->robot_file;
  }
  if (c->period_us <= 0) return Bad(error, "period_us must be > 0");
  if (c->substeps < 1) return Bad(error, "substeps must be >= 1");
  if (c->latency_cycles < 0 || c->latency_cycles > 1)
    return Bad(error, "latency_cycles must be 0 or 1");
  if (!(c->velocity_filter_hz >= 0)) return Bad(error, "velocity_filter_hz must be >= 0");
  double expected_dt = c->period_s() / c->substeps;
  if (std::abs(m->opt.timestep - expected_dt) > 1e-12)
    return Bad(error, "model timestep " + std::to_string(m->opt.timestep) +
                          " s != period_us/substeps = " + std::to_string(expected_dt) + " s");
  if (c->robot_file.empty()) return Bad(error, "no robot file (custom text rapr_robot_file)");
  std::filesystem::path p(c->robot_file);
  if (p.is_relative() && !model_dir.empty()) p = std::filesystem::path(model_dir) / p;
  if (!std::filesystem::exists(p)) return Bad(error, "robot file not found: " + p.string());
  c->robot_file = p.lexically_normal().string();
  return c;
}

}  // namespace rapr::plugin
