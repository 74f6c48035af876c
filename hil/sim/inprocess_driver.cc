#include "hil/sim/inprocess_driver.h"

#include <cstdio>

#include "drives/canopen_drive_system.h"
#include "hil/sim/faults.h"

namespace rapr::sim {

std::unique_ptr<InProcessDriver> InProcessDriver::Create(const Scenario& sc,
                                                         const std::string& scene_out_dir,
                                                         std::string* error) {
  std::unique_ptr<InProcessDriver> p(new InProcessDriver());
  PlantHalf::Options po;
  po.install_plugin = true;
  po.scene_out_dir = scene_out_dir;
  p->plant_ = PlantHalf::Create(sc, po, error);
  if (!p->plant_) return nullptr;
  plugin::HilPlugin& P = *p->plant_->plugin();
  p->ctrl_ = std::make_unique<ControllerHalf>(sc, &P.controller_side(), P.robot().home);
  p->canopen_ = p->plant_->faults() ? p->plant_->faults()->canopen()
                                    : dynamic_cast<drives::CanopenDriveSystem*>(&P.drive_system());
  return p;
}

void InProcessDriver::BeginPhase(size_t pi, const Phase& phase) {
  ctrl_->BeginPhase(pi, plant_->time_s());
  plant_->BeginPhase(phase);
  FaultInjection* f = plant_->faults();
  plant_->plugin()->SetTargetSource(f ? f->WrapTarget(ctrl_.get()) : ctrl_.get());
}

TickStatus InProcessDriver::Tick(TickRow* row) noexcept {
  plant_->ApplyOperator(row->phase_time_s, row);
  // The plugin's tick runs in the first mj_step: encoders -> feedback -> ControllerSide::Tick ->
  // command -> drives -> ctrl.
  if (!plant_->Step(nullptr, row)) {
    std::snprintf(error_, sizeof error_, "the simulation diverged at t = %.6f s", plant_->time_s());
    return TickStatus::kFailed;
  }
  const plugin::TickRecord& r = plant_->plugin()->last_tick();
  ctrl_->AfterTick(row->phase_time_s, r.drive_fault_mask, row);
  row->tau_applied_Nm = r.tau_applied_Nm;
  row->all_fresh = r.all_fresh;
  row->sync_seen = true;
  if (canopen_) {
    row->master_state = static_cast<int>(canopen_->master().state());
    row->drive_state_fault_mask = canopen_->drive_bank().fault_mask();
  }
  return TickStatus::kOk;
}

void InProcessDriver::EndPhase(size_t) { ctrl_->EndPhase(); }

}  // namespace rapr::sim
