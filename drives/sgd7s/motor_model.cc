#include "drives/sgd7s/motor_model.h"

#include "drives/encoder.h"

#include <algorithm>
#include <cmath>

namespace rapr::drives {

MotorStep MotorModel::Step(double demand, double limit, bool power, double dt) noexcept {
  MotorStep s;
  if (!std::isfinite(demand)) demand = 0;
  double lim = std::min(std::max(limit, 0.0), cfg_.peak_torque_Nm);
  if (demand > lim) {
    demand = lim;
    s.limited = true;
  } else if (demand < -lim) {
    demand = -lim;
    s.limited = true;
  }
  double t0 = torque_;
  if (dt > 0 && dt != dt_) {
    dt_ = dt;
    torque_decay_ = std::exp(-dt / std::max(cfg_.torque_time_constant_s, 1e-9));
    thermal_decay_ = std::exp(-dt / cfg_.overload_time_constant_s);
  }
  if (!power) {
    torque_ = 0;
    s.torque_avg_Nm = 0;
  } else if (dt > 0) {
    double tc = std::max(cfg_.torque_time_constant_s, 1e-9);
    double e = torque_decay_;
    torque_ = demand + (t0 - demand) * e;
    s.torque_avg_Nm = demand + (t0 - demand) * tc / dt * (1 - e);
  } else {
    s.torque_avg_Nm = t0;
  }
  s.torque_end_Nm = torque_;
  if (dt > 0) {
    double i = s.torque_avg_Nm / cfg_.rated_torque_Nm;
    double a = thermal_decay_;
    thermal_ = i * i + (thermal_ - i * i) * a;
  }
  return s;
}

bool MotorModel::overloaded() const noexcept {
  double r = cfg_.overload_continuous_ratio;
  return thermal_ > r * r;
}

bool MotorModel::overload_cleared() const noexcept {
  double r = cfg_.overload_continuous_ratio;
  return thermal_ < cfg_.overload_reset_fraction * r * r;
}

bool MotorModel::overspeed(double v) const noexcept {
  return !(std::fabs(v) <= cfg_.overspeed_rpm * 2 * M_PI / 60);  // NaN counts as overspeed
}


}  // namespace rapr::drives
