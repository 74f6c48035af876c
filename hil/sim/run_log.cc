#include "hil/sim/run_log.h"

#include <filesystem>

#include "hil/sim/plant_half.h"

namespace rapr::sim {

namespace fs = std::filesystem;

bool RunLog::Open(const RunLogOptions& o, const std::array<std::string, 9>& joints, int nq,
                  std::string* error) {
  std::error_code ec;
  fs::create_directories(o.dir, ec);
  const std::string ext = o.zstd ? ".csv.zst" : ".csv";
  if (!log_.Open((fs::path(o.dir) / (o.stem + ext)).string(), joints, o.writer, error))
    return false;
  with_qpos_ = o.qpos_every_n_ticks > 0;
  if (with_qpos_) {
    if (nq <= 0) {
      *error = "a qpos log needs the plant in this process";
      return false;
    }
    if (!qpos_.Open((fs::path(o.dir) / ("qpos" + ext)).string(), nq, o.qpos_every_n_ticks, error))
      return false;
  }
  return true;
}

void RunLog::OnStart(Session& session) {
  PlantHalf* plant = session.driver().plant();
  qpos_data_ = plant ? plant->data()->qpos : nullptr;
}

void RunLog::OnTick(Session&, const TickRow& row) noexcept {
  log_.Write(row);
  // qpos after the tick's step, at the bench time after it.
  if (with_qpos_ && qpos_data_) qpos_.Write(row.tick, row.time_after_s, qpos_data_);
}

bool RunLog::Close(std::string* error) {
  const bool a = log_.Close();
  const bool b = !with_qpos_ || qpos_.Close();
  if (!a) *error = log_.sink().error();
  if (a && !b) *error = qpos_.sink().error();
  if (!(a && b) && error->empty())
    *error = (a ? qpos_path() : path()) + ": the log could not be closed";
  return a && b;
}

}  // namespace rapr::sim
