// The session observer that writes a run's logs: the per-tick log (log_writer.h's LogWriter with
// the columns of the sides in the process) and, optionally, MuJoCo's full qpos every N ticks
// (qpos.csv[.zst], for a renderer to replay the run).
#pragma once

#include <string>

#include "hil/sim/log_writer.h"
#include "hil/sim/session.h"

namespace rapr::sim {

struct RunLogOptions {
  std::string dir;             ///< the run's folder (created)
  std::string stem = "log";    ///< file name without extension: DIR/STEM.csv[.zst]
  bool zstd = false;           ///< .csv.zst instead of .csv
  LogWriterOptions writer;     ///< sides, precision, decimation
  int qpos_every_n_ticks = 0;  ///< 0: no qpos log (needs the plant half in the process)
};

class RunLog final : public SessionObserver {
 public:
  /// Creates the files. `joints`: the robot file's joint names. `nq`: the plant's qpos size (0
  /// when there is no plant). @return false with the reason in *error.
  bool Open(const RunLogOptions& options, const std::array<std::string, 9>& joints, int nq,
            std::string* error);
  /// Flushes and closes. @return false when a write failed (the reason in *error; the rows
  /// written before the failure stay readable).
  bool Close(std::string* error);
  const std::string& path() const noexcept { return log_.sink().path(); }
  const std::string& qpos_path() const noexcept { return qpos_.sink().path(); }
  bool failed() const noexcept { return log_.sink().failed() || qpos_.sink().failed(); }

  void OnStart(Session& session) override;
  void OnTick(Session& session, const TickRow& row) noexcept override;

 private:
  LogWriter log_;
  QposWriter qpos_;
  const double* qpos_data_ = nullptr;
  bool with_qpos_ = false;
};

}  // namespace rapr::sim
