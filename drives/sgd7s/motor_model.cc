#include "drives/sgd7s/motor_model.h"

#include "drives/encoder.h"

#include <algorithm>
#include <cmath>

namespace rapr::drives {

void MotorModel::UpdateDecay(double dt) noexcept {
  dt_ = dt;
  torque_decay_ = std::exp(-dt / std::max(cfg_.torque_time_constant_s, 1e-9));
  thermal_decay_ = std::exp(-dt / cfg_.overload_time_constant_s);
}

bool MotorModel::overload_cleared() const noexcept {
  double r = cfg_.overload_continuous_ratio;
  return thermal_ < cfg_.overload_reset_fraction * r * r;
}

}  // namespace rapr::drives
