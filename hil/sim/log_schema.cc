#include "hil/sim/log_schema.h"

#include <charconv>
#include <cmath>
#include <cstring>

namespace rapr::sim {

namespace {

// How a column's numbers are printed in kCompact (kExact: shortest round trip, integers as such).
enum class Fmt : uint8_t { kInt, kFixed6, kG4, kG6, kG7, kG9 };

enum class Kind : uint8_t {
  kScalar,  // one column named `name`
  kJoints,  // nine columns name_<joint>_unit
  kPose,    // seven columns name_x_m .. name_qz
};

enum Side : uint8_t { kId = 0, kCtl = 1, kPl = 2 };  // kId: in every log

struct Group {
  const char* name;
  const char* unit;  // kJoints only
  Kind kind;
  uint8_t side;
  Fmt fmt;
  double (*get)(const TickRow& r, int i);           // i: joint; null for kPose
  const Pose& (*pose)(const TickRow& r) = nullptr;  // kPose only
};

// The schema, in file order. Today's column order (the runner's log.csv) first, then the columns
// the split logs had on their own.
const Group kGroups[] = {
    {"time_s", "", Kind::kScalar, kId, Fmt::kFixed6,
     [](const TickRow& r, int) { return r.time_s; }},
    {"tick", "", Kind::kScalar, kId, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.tick); }},
    {"phase", "", Kind::kScalar, kId, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.phase); }},
    {"mode", "", Kind::kScalar, kCtl, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.mode); }},
    {"controller_flags", "", Kind::kScalar, kCtl, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.controller_flags); }},
    {"drive_fault_mask", "", Kind::kScalar, kCtl, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.drive_fault_mask); }},
    {"saturation_scale", "", Kind::kScalar, kCtl, Fmt::kG6,
     [](const TickRow& r, int) { return r.saturation_scale; }},
    {"q_meas", "rad", Kind::kJoints, kCtl, Fmt::kG9,
     [](const TickRow& r, int i) { return r.q_meas_rad[i]; }},
    {"qdot_est", "rad_per_s", Kind::kJoints, kCtl, Fmt::kG7,
     [](const TickRow& r, int i) { return r.qdot_est_rad_per_s[i]; }},
    {"q_true", "rad", Kind::kJoints, kPl, Fmt::kG9,
     [](const TickRow& r, int i) { return r.q_true_rad[i]; }},
    {"tau_cmd", "Nm", Kind::kJoints, kCtl, Fmt::kG7,
     [](const TickRow& r, int i) { return r.tau_cmd_Nm[i]; }},
    {"tau_applied", "Nm", Kind::kJoints, kPl, Fmt::kG7,
     [](const TickRow& r, int i) { return r.tau_applied_Nm[i]; }},
    {"p_est", "", Kind::kPose, kCtl, Fmt::kG9, nullptr,
     [](const TickRow& r) -> const Pose& { return r.pose_est; }},
    {"p_true", "", Kind::kPose, kPl, Fmt::kG9, nullptr,
     [](const TickRow& r) -> const Pose& { return r.pose_true; }},
    {"p_target", "", Kind::kPose, kCtl, Fmt::kG9, nullptr,
     [](const TickRow& r) -> const Pose& { return r.pose_target; }},
    {"ft_fx_N", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.ft_force_N.x(); }},
    {"ft_fy_N", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.ft_force_N.y(); }},
    {"ft_fz_N", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.ft_force_N.z(); }},
    {"ft_tx_Nm", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.ft_torque_Nm.x(); }},
    {"ft_ty_Nm", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.ft_torque_Nm.y(); }},
    {"ft_tz_Nm", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.ft_torque_Nm.z(); }},
    {"op_fx_N", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.op_force_N.x(); }},
    {"op_fy_N", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.op_force_N.y(); }},
    {"op_fz_N", "", Kind::kScalar, kPl, Fmt::kG6,
     [](const TickRow& r, int) { return r.op_force_N.z(); }},
    {"closure_violation_m", "", Kind::kScalar, kPl, Fmt::kG4,
     [](const TickRow& r, int) { return r.closure_violation_m; }},
    {"master_state", "", Kind::kScalar, kCtl, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.master_state); }},
    {"all_fresh", "", Kind::kScalar, kCtl, Fmt::kInt,
     [](const TickRow& r, int) { return r.all_fresh ? 1.0 : 0.0; }},
    {"drive_state_fault_mask", "", Kind::kScalar, kPl, Fmt::kInt,
     [](const TickRow& r, int) { return static_cast<double>(r.drive_state_fault_mask); }},
    {"sync_seen", "", Kind::kScalar, kPl, Fmt::kInt,
     [](const TickRow& r, int) { return r.sync_seen ? 1.0 : 0.0; }},
};

bool InLog(const Group& g, LogSides sides) {
  return g.side == kId || (g.side & static_cast<uint8_t>(sides)) != 0;
}

int Count(Kind k) { return k == Kind::kJoints ? 9 : k == Kind::kPose ? 7 : 1; }

constexpr const char* kPoseSuffix[7] = {"x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"};

// One number. Longest: "-1.2345678901234567e-308" (24) for kExact.
char* Put(char* p, char* end, double v, Fmt f, LogPrecision prec) noexcept {
  if (std::isnan(v)) {
    std::memcpy(p, "nan", 3);
    return p + 3;
  }
  if (std::isinf(v)) {
    if (v < 0) *p++ = '-';
    std::memcpy(p, "inf", 3);
    return p + 3;
  }
  std::to_chars_result r;
  if (f == Fmt::kInt) {
    r = std::to_chars(p, end, static_cast<long long>(v));
  } else if (prec == LogPrecision::kExact) {
    r = std::to_chars(p, end, v);
  } else {
    switch (f) {
      case Fmt::kFixed6:
        r = std::to_chars(p, end, v, std::chars_format::fixed, 6);
        break;
      case Fmt::kG4:
        r = std::to_chars(p, end, v, std::chars_format::general, 4);
        break;
      case Fmt::kG6:
        r = std::to_chars(p, end, v, std::chars_format::general, 6);
        break;
      case Fmt::kG7:
        r = std::to_chars(p, end, v, std::chars_format::general, 7);
        break;
      default:
        r = std::to_chars(p, end, v, std::chars_format::general, 9);
        break;
    }
  }
  return r.ec == std::errc() ? r.ptr : p;
}

}  // namespace

std::vector<std::string> LogColumnNames(const std::array<std::string, 9>& joints, LogSides sides) {
  std::vector<std::string> out;
  for (const Group& g : kGroups) {
    if (!InLog(g, sides)) continue;
    switch (g.kind) {
      case Kind::kScalar:
        out.emplace_back(g.name);
        break;
      case Kind::kJoints:
        for (const std::string& j : joints)
          out.push_back(std::string(g.name) + "_" + j + "_" + g.unit);
        break;
      case Kind::kPose:
        for (const char* s : kPoseSuffix) out.push_back(std::string(g.name) + "_" + s);
        break;
    }
  }
  return out;
}

size_t LogRowMaxChars(LogSides sides) {
  // Computed once per set of sides (FormatLogRow checks it on every row).
  static const std::array<size_t, 4> kMax = [] {
    std::array<size_t, 4> m{};
    for (uint8_t s = 1; s <= 3; ++s) {
      size_t n = 0;
      for (const Group& g : kGroups)
        if (InLog(g, static_cast<LogSides>(s)))
          n += static_cast<size_t>(Count(g.kind)) * 32;  // number + comma
      m[s] = n + 320 + 1;  // fixed-format time of a huge value: 308 digits at most; newline
    }
    return m;
  }();
  return kMax[static_cast<uint8_t>(sides) & 3];
}

size_t FormatLogRow(const TickRow& row, LogSides sides, LogPrecision prec, char* buf,
                    size_t capacity) noexcept {
  if (capacity < LogRowMaxChars(sides)) return 0;
  char* p = buf;
  char* const end = buf + capacity;
  bool first = true;
  for (const Group& g : kGroups) {
    if (!InLog(g, sides)) continue;
    if (g.kind == Kind::kPose) {
      const Pose& pose = g.pose(row);
      const Eigen::Vector4d q = pose.quaternion_wxyz();
      const double v[7] = {
          pose.p_WP_W.x(), pose.p_WP_W.y(), pose.p_WP_W.z(), q[0], q[1], q[2], q[3]};
      for (double x : v) {
        if (!first) *p++ = ',';
        first = false;
        p = Put(p, end, x, g.fmt, prec);
      }
      continue;
    }
    for (int i = 0, n = Count(g.kind); i < n; ++i) {
      if (!first) *p++ = ',';
      first = false;
      p = Put(p, end, g.get(row, i), g.fmt, prec);
    }
  }
  *p++ = '\n';
  return static_cast<size_t>(p - buf);
}

}  // namespace rapr::sim
