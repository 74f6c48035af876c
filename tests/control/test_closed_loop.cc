// Closed loop of (17)+(18) on the model's own dynamics M(x) t_dot = J^T tau - C t - g + w_e, RK4 at
// 0.1 ms with the pose on SE(3) (unit quaternion). The storage function (19)
// V = 1/2 e^T M e + 1/2 zeta^T K zeta (e = t* - t) must not increase with w_e = 0, and the energy
// must balance: V(0) - V(T) = int e^T D e dt; with a push, dV = -int e^T D e - int e^T w_e.
#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <cmath>
#include <functional>

#include "plugin/control/controller.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using namespace rapr::control;
using Catch::Matchers::WithinAbs;
using rapr::test::Rapr9;

namespace {

// The state integrated: pose (p, unit quaternion), twist and three energy integrals.
struct SimState {
  Vector3d p;
  Eigen::Vector4d quat;  // w, x, y, z
  Vector6d t;
  double dissipated = 0;  // int e^T D e dt
  double work_ext = 0;    // int w_e^T t dt
  double work_act = 0;    // int tau^T q_dot dt
};

struct Deriv {
  Vector3d p;
  Eigen::Vector4d quat;
  Vector6d t;
  double dissipated, work_ext, work_act;
};

Pose PoseOf(const SimState& s) {
  return Pose::FromQuaternion(s.p, s.quat);  // normalises
}

class ClosedLoop {
 public:
  ClosedLoop(const ControllerConfig& cfg, const Target& target,
             std::function<Vector6d(double)> push)
      : cfg_(cfg),
        ctl_(Rapr9(), cfg),
        kin_(Rapr9()),
        dyn_(Rapr9()),
        target_(target),
        push_(std::move(push)) {}

  // D and K of the law acting (task or collaborative).
  const Matrix6d& D() const {
    return cfg_.mode == ControlMode::kCollaborative ? cfg_.collaborative_D : cfg_.task_gains.D;
  }
  Matrix6d K() const {
    return cfg_.mode == ControlMode::kCollaborative ? Matrix6d::Zero() : cfg_.task_gains.K;
  }

  // Right-hand side; also reports the energies at s.
  Deriv F(double time, const SimState& s) {
    Pose x = PoseOf(s);
    Vector9d q;
    REQUIRE(kin_.InverseKinematics(x, &q) == IkStatus::kOk);
    ControllerOutput out;
    ctl_.StepFromPose(x, s.t, q, target_, &out);
    REQUIRE((out.flags & (kFlagFault | kFlagSaturated)) == 0);
    // The plant: the same model, evaluated here.
    KinematicState st;
    kin_.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    Matrix96d Jdot;
    kin_.JacobianDerivative(st, s.t, &Jdot);
    DynamicsTerms dt;
    dyn_.Compute(st, s.t, Jdot, cfg_.dynamics, &dt);
    const Vector6d we = push_(time);
    Vector6d rhs = st.J.transpose() * out.tau_Nm - dt.C * s.t - dt.g + we;
    Deriv d;
    d.p = s.t.head<3>();
    const Vector3d w = s.t.tail<3>();
    const Eigen::Vector4d& qq = s.quat;  // q_dot = 1/2 (0, w) * q (w in the base frame)
    d.quat << -0.5 * w.dot(qq.tail<3>()), 0.5 * (qq[0] * w + w.cross(Vector3d(qq.tail<3>())));
    d.t = dt.M.ldlt().solve(rhs);
    const Vector6d e = target_.twist - s.t;
    d.dissipated = e.dot(D() * e);
    d.work_ext = we.dot(s.t);
    d.work_act = out.tau_Nm.dot(st.J * s.t);
    last_M_ = dt.M;
    last_zeta_ = out.zeta;
    last_PE_ = dyn_.PotentialEnergy(st, cfg_.dynamics);
    return d;
  }

  // V, kinetic and potential energy at s (evaluates F for M and zeta).
  void Energies(double time, const SimState& s, double* V, double* KE, double* PE) {
    F(time, s);
    const Vector6d e = target_.twist - s.t;
    *V = 0.5 * e.dot(last_M_ * e) + 0.5 * last_zeta_.dot(K() * last_zeta_);
    *KE = 0.5 * s.t.dot(last_M_ * s.t);
    *PE = last_PE_;
  }

  static SimState Add(const SimState& s, const Deriv& d, double h) {
    SimState r;
    r.p = s.p + h * d.p;
    r.quat = s.quat + h * d.quat;
    r.t = s.t + h * d.t;
    r.dissipated = s.dissipated + h * d.dissipated;
    r.work_ext = s.work_ext + h * d.work_ext;
    r.work_act = s.work_act + h * d.work_act;
    return r;
  }

  SimState Step(double time, const SimState& s, double h) {
    Deriv k1 = F(time, s);
    Deriv k2 = F(time + h / 2, Add(s, k1, h / 2));
    Deriv k3 = F(time + h / 2, Add(s, k2, h / 2));
    Deriv k4 = F(time + h, Add(s, k3, h));
    SimState r = s;
    auto comb = [&](auto Deriv::*m) { return (k1.*m + 2 * (k2.*m) + 2 * (k3.*m) + k4.*m) / 6.0; };
    r.p += h * comb(&Deriv::p);
    r.quat += h * comb(&Deriv::quat);
    r.quat.normalize();
    r.t += h * comb(&Deriv::t);
    r.dissipated += h * comb(&Deriv::dissipated);
    r.work_ext += h * comb(&Deriv::work_ext);
    r.work_act += h * comb(&Deriv::work_act);
    return r;
  }

 private:
  ControllerConfig cfg_;
  Controller ctl_;
  RobotKinematics kin_;
  RobotDynamics dyn_;
  Target target_;
  std::function<Vector6d(double)> push_;
  Matrix6d last_M_;
  Vector6d last_zeta_;
  double last_PE_ = 0;
};

SimState Start(const Vector3d& dp, const Vector3d& rot, const Vector6d& t0) {
  Pose x = Rapr9().home;
  x.p_WP_W += dp;
  x.R_WB = rapr::test::ExpSO3(rot) * x.R_WB;
  SimState s;
  s.p = x.p_WP_W;
  Eigen::Vector4d q = x.quaternion_wxyz();
  s.quat = q;
  s.t = t0;
  return s;
}

// A smooth half-sine push on [t0, t0 + T].
Vector6d HalfSine(double time, double t0, double T, const Vector6d& peak) {
  if (time < t0 || time > t0 + T) return Vector6d::Zero();
  return peak * std::sin(M_PI * (time - t0) / T);
}

constexpr double kDt = 1e-4;

}  // namespace

TEST_CASE("task mode, w_e = 0: the storage function never increases and the energy balances",
          "[closed_loop][passivity]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  cfg.mode = ControlMode::kTask;
  Target target;
  target.pose = Rapr9().home;
  Vector6d t0;
  t0 << 0.05, -0.03, 0.02, 0.4, -0.3, 0.5;
  ClosedLoop sim(cfg, target, [](double) { return Vector6d::Zero(); });
  SimState s = Start(Vector3d(0.015, -0.01, 0.01), Vector3d(0.15, -0.1, 0.2), t0);
  double V0, KE, PE;
  sim.Energies(0, s, &V0, &KE, &PE);
  REQUIRE(V0 > 0.05);
  double V_prev = V0, V = V0, max_rise = 0;
  const int steps = 4000;  // 0.4 s, a few oscillation periods
  for (int n = 0; n < steps; ++n) {
    s = sim.Step(n * kDt, s, kDt);
    sim.Energies((n + 1) * kDt, s, &V, &KE, &PE);
    max_rise = std::max(max_rise, V - V_prev);
    V_prev = V;
  }
  INFO("V(0) = " << V0 << " J, V(T) = " << V << " J, dissipated " << s.dissipated
                 << " J, largest one-step rise " << max_rise << " J");
  CHECK(max_rise <= 1e-10 * V0);  // never increases (RK4 error is far below this)
  CHECK(V0 - V > 0.05 * V0);      // and the damping does remove energy
  CHECK_THAT(V0 - V, WithinAbs(s.dissipated, 1e-7 * V0));
}

TEST_CASE("task mode with a push: dV = -int e^T D e dt - int e^T w_e dt",
          "[closed_loop][passivity]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  Target target;
  target.pose = Rapr9().home;
  Vector6d peak;
  peak << 3, -2, 4, 0.03, 0.02, -0.05;
  ClosedLoop sim(cfg, target, [&](double time) { return HalfSine(time, 0.02, 0.05, peak); });
  SimState s = Start(Vector3d(0.005, 0, 0), Vector3d::Zero(), Vector6d::Zero());
  double V0, V, KE, PE;
  sim.Energies(0, s, &V0, &KE, &PE);
  for (int n = 0; n < 2000; ++n) s = sim.Step(n * kDt, s, kDt);
  sim.Energies(2000 * kDt, s, &V, &KE, &PE);
  // e = -t here (t* = 0), so -int e^T w_e = int t^T w_e = work_ext.
  INFO("V0 " << V0 << " V " << V << " dissipated " << s.dissipated << " work " << s.work_ext);
  CHECK(std::abs(s.work_ext) > 1e-4);  // the push did work
  CHECK_THAT(V - V0, WithinAbs(-s.dissipated + s.work_ext, 1e-7 * (V0 + std::abs(s.work_ext))));
}

TEST_CASE("collaborative mode, D = 0: the push's work is the change of kinetic energy",
          "[closed_loop][passivity]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  cfg.mode = ControlMode::kCollaborative;
  REQUIRE(cfg.collaborative_D.isZero(0));
  Target target;
  target.pose = Rapr9().home;
  Vector6d peak;
  peak << 2, 1, -1.5, 0.02, -0.03, 0.04;
  ClosedLoop sim(cfg, target, [&](double time) { return HalfSine(time, 0.01, 0.05, peak); });
  SimState s = Start(Vector3d(0.01, 0.0, -0.01), Vector3d(0.05, 0, 0), Vector6d::Zero());
  double V0, KE0, PE0, V, KE, PE;
  sim.Energies(0, s, &V0, &KE0, &PE0);
  REQUIRE(KE0 == 0);
  double KE_after_push = 0;
  for (int n = 0; n < 2500; ++n) {
    s = sim.Step(n * kDt, s, kDt);
    if (n == 700) sim.Energies((n + 1) * kDt, s, &V, &KE_after_push, &PE);
  }
  sim.Energies(2500 * kDt, s, &V, &KE, &PE);
  INFO("KE " << KE << " J, work of w_e " << s.work_ext << " J, actuator work " << s.work_act
             << " J, PE change " << PE - PE0 << " J");
  REQUIRE(s.work_ext > 1e-3);
  // After the push nothing adds or removes energy: KE stays at the push's work.
  CHECK_THAT(KE, WithinAbs(s.work_ext, 1e-8 + 1e-7 * s.work_ext));
  CHECK_THAT(KE_after_push, WithinAbs(KE, 1e-8 + 1e-7 * s.work_ext));
  // With gravity: kinetic + potential energy change = work of w_e + work of the actuators
  // (which, compensating gravity exactly, is the potential-energy change).
  CHECK(std::abs(PE - PE0) > 1e-3);
  CHECK_THAT((KE + PE) - (KE0 + PE0),
             WithinAbs(s.work_ext + s.work_act, 1e-7 * (1 + std::abs(PE - PE0))));
}
