// The per-tick CSV log of a run: one row per tick, units in the header names, buffered and flushed
// every 200 ticks and on Close(), so that a run stopped between ticks leaves only complete rows.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "plugin/mujoco/hil_plugin.h"

namespace rapr::sim {

class TickLog {
 public:
  TickLog() = default;
  ~TickLog() { Close(); }
  TickLog(const TickLog&) = delete;
  TickLog& operator=(const TickLog&) = delete;

  /// Creates the file and writes the header. @return false with the reason in *error.
  /// `joints`: the robot file's joint names (robot order), used in the column names.
  bool Open(const std::string& path, const std::array<std::string, 9>& joints, std::string* error);
  bool is_open() const { return f_ != nullptr; }

  /// One row. Forces in the world frame.
  void Row(size_t phase, const plugin::TickRecord& r, const robot::Vector3d& ft_force_N,
           const robot::Vector3d& ft_torque_Nm, const robot::Vector3d& op_force_N,
           double closure_violation_m);
  void Close();

 private:
  FILE* f_ = nullptr;
  std::vector<char> buffer_;
  uint64_t rows_ = 0;
};

}  // namespace rapr::sim
