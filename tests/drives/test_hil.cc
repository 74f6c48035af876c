// The HIL plugin with the ideal drive and with the nine emulated CANopen drives + master: the same
// motion, compared. The differences come from the torque lag (250 µs), the 0.1 %-of-rated torque
// quantisation of 0x6071 and the encoder floor vs round; the test states the tolerances.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include "drives/canopen_drive_system.h"
#include "plugin/mujoco/rapr_plugin.h"
#include "plugin/tick/drive_config.h"

namespace {

const std::string kSrc = RAPR_SOURCE_DIR;

// Vertical sinusoid of the platform about home: 15 mm at 1 Hz.
class Heave final : public rapr::plugin::TargetSource {
 public:
  explicit Heave(const rapr::robot::Pose& home) : home_(home) {}
  void Sample(double t, rapr::control::Target* target) noexcept override {
    const double w = 2 * M_PI * 1.0, a = 0.015;
    target->pose = home_;
    target->pose.p_WP_W.z() += a * std::sin(w * t);
    target->twist.setZero();
    target->accel.setZero();
    target->twist[2] = a * w * std::cos(w * t);
    target->accel[2] = -a * w * w * std::sin(w * t);
  }

 private:
  rapr::robot::Pose home_;
};

struct Trace {
  std::vector<std::array<double, 9>> q;
  std::vector<Eigen::Vector3d> p;
  uint32_t faults = 0;
  bool ok = false;
};

Trace Run(bool canopen, int steps) {
  Trace tr;
  char err[1000];
  mjModel* m = mj_loadXML((kSrc + "/scenes/rapr9.xml").c_str(), nullptr, err, sizeof err);
  REQUIRE(m != nullptr);
  mjData* d = mj_makeData(m);
  rapr_plugin* h = rapr_plugin_create(m, d, (kSrc + "/scenes").c_str(), nullptr, err, sizeof err);
  REQUIRE(h != nullptr);
  auto* P = rapr::plugin::Instance(h);
  if (canopen) {
    auto ds = std::make_unique<rapr::drives::CanopenDriveSystem>(
        rapr::tick::CanopenConfigFor(P->robot(), P->config().period_us));
    REQUIRE(ds->booted());
    P->SetDriveSystem(std::move(ds));
    P->Reset(m, d);
  }
  Heave heave(P->robot().home);
  P->SetTargetSource(&heave);
  for (int k = 0; k < steps; ++k) {
    mj_step(m, d);
    const auto& r = P->last_tick();
    tr.q.push_back(r.q_true_rad);
    tr.p.push_back(r.pose_true.p_WP_W);
    if (k > 0) tr.faults |= r.drive_fault_mask;
  }
  tr.ok = true;
  rapr_plugin_destroy(h);
  mj_deleteData(d);
  mj_deleteModel(m);
  return tr;
}

}  // namespace

TEST_CASE("HIL: nine CANopen drives + master agree with the ideal drive", "[hil]") {
  const int steps = 3000;  // 1.5 s at 2 kHz
  Trace ideal = Run(false, steps);
  Trace co = Run(true, steps);
  REQUIRE(ideal.ok);
  REQUIRE(co.ok);
  CHECK(ideal.faults == 0);
  CHECK(co.faults == 0);
  double dq = 0, dp = 0, motion = 0;
  for (int k = 0; k < steps; ++k) {
    for (int j = 0; j < 9; ++j) dq = std::max(dq, std::fabs(ideal.q[k][j] - co.q[k][j]));
    dp = std::max(dp, (ideal.p[k] - co.p[k]).norm());
    motion = std::max(motion, (ideal.p[k] - ideal.p[0]).norm());
  }
  INFO("max joint difference " << dq << " rad, max platform difference " << dp * 1e3
                               << " mm, platform motion " << motion * 1e3 << " mm");
  CHECK(motion > 0.01);  // the platform really moved
  CHECK(dq < 1e-3);      // stated tolerance: 1 mrad joint side (measured ~0.3)
  CHECK(dp < 0.2e-3);    // and 0.2 mm at the platform (measured ~0.07)
  WARN("ideal vs CANopen: max joint difference " << dq * 1e3 << " mrad, max platform difference "
                                                 << dp * 1e3 << " mm over " << motion * 1e3
                                                 << " mm of motion");
}
