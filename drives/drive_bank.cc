#include "drives/drive_bank.h"

#include <stdexcept>

namespace rapr::drives {

DriveBank::DriveBank(const DriveBankConfig& c) : cfg_(c) {
  powered_.fill(true);
  if (!(cfg_.belt_ratio > 0)) throw std::invalid_argument("DriveBank: belt_ratio <= 0");
  for (int k = 0; k < kNumJoints; ++k) {
    drives_[k] = std::make_unique<Sgd7sNode>(cfg_.node_ids[k], cfg_.drive);
    drives_[k]->ShareAcceptanceEpoch(epoch_.get());
    encoders_[k].quantiser.bits_per_turn = cfg_.drive.motor.encoder_bits_per_turn;
    encoders_[k].belt_ratio = cfg_.belt_ratio;
    encoders_[k].zero_offset_rad = cfg_.encoder_zero_offset_rad[k];
  }
}

void DriveBank::PowerOn() noexcept {
  for (auto& d : drives_) d->PowerOn();
  powered_.fill(true);
}

void DriveBank::SetPowered(int joint, bool on) noexcept {
  const size_t k = static_cast<size_t>(joint);
  if (on && !powered_[k]) drives_[k]->PowerOn();
  powered_[k] = on;
}

void DriveBank::Process(uint32_t elapsed_us, const std::array<canopen::FrameSink*, kNumJoints>& tx,
                        PlantJointTorque* applied) noexcept {
  for (int k = 0; k < kNumJoints; ++k) {
    if (!powered_[k]) {
      if (applied) applied->torque_Nm[k] = 0;
      continue;
    }
    drives_[k]->Process(elapsed_us, *tx[k]);
    if (applied) applied->torque_Nm[k] = drives_[k]->applied_torque_Nm() * cfg_.belt_ratio;
  }
}

void DriveBank::Sample(const PlantJointState& state,
                       const std::array<canopen::FrameSink*, kNumJoints>& tx) noexcept {
  for (int k = 0; k < kNumJoints; ++k) {
    if (!powered_[k]) continue;
    drives_[k]->SamplePlant(encoders_[k].MotorAngle(state.position_rad[k]),
                            state.velocity_rad_per_s[k] * cfg_.belt_ratio);
    drives_[k]->SendSyncTpdos(*tx[k]);
  }
}

uint32_t DriveBank::fault_mask() const noexcept {
  uint32_t mask = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    const cia402::State s = drives_[k]->state();
    if (s == cia402::State::kFault || s == cia402::State::kFaultReactionActive) mask |= 1u << k;
  }
  return mask;
}

}  // namespace rapr::drives
