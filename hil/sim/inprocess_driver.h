// The in-process tick of the session loop (`rapr run`): the plant (PlantHalf) with the rapr plugin
// installed, whose tick — encoders, the drives (ideal, or the nine emulated CANopen drives and the
// master on an in-memory bus), ControllerSide::Tick with ControllerHalf's target — runs inside
// mj_step's mjcb_control, as a MuJoCo-hosted robot does.
#pragma once

#include <memory>
#include <string>

#include "hil/sim/controller_half.h"
#include "hil/sim/plant_half.h"
#include "hil/sim/session.h"

namespace rapr::drives {
class CanopenDriveSystem;
}

namespace rapr::sim {

class InProcessDriver final : public TickDriver {
 public:
  /// @return null with the reason in *error (see PlantHalf::Create). `scene_out_dir`: where a
  ///         generated plant scene is written.
  static std::unique_ptr<InProcessDriver> Create(const Scenario& scenario,
                                                 const std::string& scene_out_dir,
                                                 std::string* error);

  void BeginPhase(size_t pi, const Phase& phase) override;
  TickStatus Tick(TickRow* row) noexcept override;
  void EndPhase(size_t pi) override;
  double time_s() const noexcept override { return plant_->time_s(); }
  std::string error() const override { return error_; }
  PlantHalf* plant() noexcept override { return plant_.get(); }
  ControllerHalf* controller() noexcept override { return ctrl_.get(); }

 private:
  InProcessDriver() = default;
  std::unique_ptr<PlantHalf> plant_;
  std::unique_ptr<ControllerHalf> ctrl_;
  drives::CanopenDriveSystem* canopen_ = nullptr;  ///< the plugin's drives when CANopen
  char error_[128] = "";                           ///< set on the tick path: no allocation
};

}  // namespace rapr::sim
