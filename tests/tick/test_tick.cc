// The encoder consistency monitor's arithmetic: Cholesky6 against Eigen::LLT, EncoderParity against
// the monitor's straightforward Eigen form (as ControllerSide::Monitor computed it before
// encoder_parity.h) on joint and Jacobian histories of the robot moving along a twist.
#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>

#include "plugin/robot/kinematics.h"
#include "plugin/robot/cholesky6.h"
#include "plugin/tick/encoder_parity.h"
#include "tests/common/robot_test_util.h"

using rapr::robot::Matrix6d;
using rapr::robot::Matrix96d;
using rapr::robot::Vector6d;
using rapr::robot::Vector9d;
using rapr::robot::Cholesky6;
using rapr::tick::EncoderParity;

namespace {

// The monitor's formulas in their straightforward form (the code before encoder_parity.h).
struct Reference {
  bool ok = false;
  double residual_rad = 0, threshold_rad = 0;
  int joint = -1;
};
Reference ReferenceParity(const Matrix96d& Jn, const Matrix96d& Jo, const Vector9d& dq, double thr0,
                          double rel) {
  Reference out;
  Matrix96d Jm = Jn;
  Jm += Jo;
  Jm *= 0.5;
  const Eigen::LLT<Matrix6d> llt(rapr::robot::TransposeTimes(Jm, Jm));
  if (llt.info() != Eigen::Success) return out;
  out.ok = true;
  Vector6d rhs;
  rhs.noalias() = Jm.transpose() * dq;
  Vector9d r = dq;
  r.noalias() -= Jm * llt.solve(rhs);
  out.residual_rad = r.norm();
  const Vector6d dx = llt.solve(rhs);
  Matrix96d dJ = Jn;
  dJ -= Jo;
  Vector9d lin;
  lin.noalias() = dJ * dx;
  out.threshold_rad = thr0 + rel * dq.norm() + lin.norm();
  double best_score = -1;
  for (int m = 0; m < 9; ++m) {
    const Vector6d Jr = Jm.row(m).transpose();
    const double Pmm = 1.0 - Jr.dot(llt.solve(Jr));
    if (!(Pmm > 1e-9)) continue;
    const double score = std::abs(r[m]) / std::sqrt(Pmm);
    if (score > best_score) {
      best_score = score;
      out.joint = m;
    }
  }
  return out;
}

bool Close(double a, double b, double rel = 1e-12) {
  return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b));
}

Matrix6d RandomSpd(std::mt19937& rng, double cond_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix96d B;
  for (int c = 0; c < 6; ++c)
    for (int r = 0; r < 9; ++r) B(r, c) = n(rng) * std::pow(cond_scale, c);
  return rapr::robot::Gram(B);
}

}  // namespace

TEST_CASE("Cholesky6 factors and solves as Eigen::LLT", "[tick][cholesky]") {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int t = 0; t < 500; ++t) {
    const double cond_scale = t % 3 == 0 ? 1.0 : (t % 3 == 1 ? 0.1 : 10.0);
    Matrix6d A = RandomSpd(rng, cond_scale);
    // The factor reads the lower triangle only (as Eigen::LLT): garbage above must not matter.
    Matrix6d Au = A;
    for (int c = 1; c < 6; ++c)
      for (int r = 0; r < c; ++r) Au(r, c) = 1e6 * n(rng);
    const Eigen::LLT<Matrix6d> llt(A);
    REQUIRE(llt.info() == Eigen::Success);
    Cholesky6 ch;
    REQUIRE(ch.Factor(Au));
    const Matrix6d L = llt.matrixL();
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j <= i; ++j) {
        INFO("trial " << t << " L(" << i << "," << j << ") " << ch.L(i, j) << " vs " << L(i, j));
        CHECK(std::abs(ch.L(i, j) - L(i, j)) <= 1e-12 * L.row(i).norm());
      }
    Vector6d b;
    for (int i = 0; i < 6; ++i) b[i] = n(rng);
    const Vector6d x_ref = llt.solve(b), x = ch.Solve(b);
    INFO("trial " << t);
    CHECK((x - x_ref).norm() <= 1e-12 * x_ref.norm() * std::pow(cond_scale, t % 3 == 1 ? -10 : 0));
    CHECK((A * x - b).norm() <= 1e-9 * b.norm() * std::pow(cond_scale, t % 3 == 1 ? -10 : 0));
  }
}

TEST_CASE("Cholesky6 refuses what Eigen::LLT refuses", "[tick][cholesky]") {
  std::mt19937 rng(11);
  // Indefinite: a negative eigenvalue.
  Matrix6d A = RandomSpd(rng, 1.0);
  A -= 100 * Matrix6d::Identity() * A.trace();
  Cholesky6 ch;
  CHECK_FALSE(ch.ok());  // never factored
  REQUIRE(ch.Factor(RandomSpd(rng, 1.0)));
  CHECK(ch.ok());
  CHECK(Eigen::LLT<Matrix6d>(A).info() != Eigen::Success);
  CHECK_FALSE(ch.Factor(A));
  CHECK_FALSE(ch.ok());  // the last Factor() failed
  // Singular: an exact zero row and column (a joint-space direction no joint sees), pivot 0.
  for (int k = 0; k < 6; ++k) {
    Matrix6d S = RandomSpd(rng, 1.0);
    S.row(k).setZero();
    S.col(k).setZero();
    CHECK(Eigen::LLT<Matrix6d>(S).info() != Eigen::Success);
    CHECK_FALSE(ch.Factor(S));
  }
  // Zero.
  CHECK(Eigen::LLT<Matrix6d>(Matrix6d::Zero()).info() != Eigen::Success);
  CHECK_FALSE(ch.Factor(Matrix6d::Zero()));
}

namespace {
// A window of the robot moving along a constant twist: J and q at both ends.
struct Window {
  Matrix96d J_now, J_old;
  Vector9d q_now, q_old;
};
bool MakeWindow(const rapr::robot::RobotKinematics& kin, std::mt19937& rng, double speed,
                int ticks, Window* w) {
  rapr::robot::Pose x0;
  Vector9d q0, q1;
  if (!rapr::test::RandomReachablePose(kin, rng, &x0, &q0, 0.6, 0.05)) return false;
  const Vector6d t = rapr::test::RandomTwist(rng, 0.3 * speed, speed);
  const rapr::robot::Pose x1 = rapr::test::Move(x0, t, ticks * 0.0005);
  if (kin.InverseKinematics(x1, &q1) != rapr::robot::IkStatus::kOk) return false;
  rapr::robot::KinematicState s0, s1;
  kin.Evaluate(x0, q0, &s0);
  kin.Evaluate(x1, q1, &s1);
  if (!s0.valid || !s1.valid) return false;
  w->J_old = s0.J;
  w->J_now = s1.J;
  w->q_old = q0;
  w->q_now = q1;
  return true;
}
}  // namespace

TEST_CASE("EncoderParity gives the monitor's residual, threshold and joint as its plain form",
          "[tick][monitor]") {
  const rapr::robot::RobotKinematics kin(rapr::test::Rapr9());
  std::mt19937 rng(2026);
  const double thr0 = 2e-4, rel = 0.1;  // DegradedConfig's defaults
  int windows = 0, tripped = 0, named = 0;
  for (int t = 0; t < 400; ++t) {
    Window w;
    const double speed = 0.05 + 0.15 * (t % 7);  // the monitor watches joints below 1 rad/s
    const int ticks = 1 + t % 40;
    if (!MakeWindow(kin, rng, speed, ticks, &w)) continue;
    ++windows;
    Vector9d dq = w.q_now - w.q_old;
    // Every third window: joint m's encoder froze at the window's start (q_now(m) = q_old(m)), or
    // jumped.
    const int m = t % 9;
    const int kind = t % 3;
    if (kind == 1) dq[m] = 0;
    if (kind == 2) dq[m] += (t % 2 ? 1 : -1) * 0.01;
    EncoderParity p;
    const bool ok = p.Evaluate(w.J_now, w.J_old, dq, thr0, rel);
    const Reference ref = ReferenceParity(w.J_now, w.J_old, dq, thr0, rel);
    INFO("window " << t << " speed " << speed << " ticks " << ticks << " joint " << m << " kind "
                   << kind);
    REQUIRE(ok == ref.ok);
    if (!ok) continue;
    INFO("|r| " << p.residual_rad << " vs " << ref.residual_rad << ", threshold "
                << p.threshold_rad << " vs " << ref.threshold_rad);
    // |r| is a difference of terms of the size of |dq|: equal to rounding of those.
    CHECK(std::abs(p.residual_rad - ref.residual_rad) <=
          1e-12 * std::max(ref.residual_rad, dq.norm()));
    // The trip margin (parity_peak_ratio's terms): the threshold is >= 0.1 |dq|.
    CHECK(std::abs(p.residual_rad / p.threshold_rad - ref.residual_rad / ref.threshold_rad) <=
          1e-11 * std::max(1.0, ref.residual_rad / ref.threshold_rad));
    CHECK(Close(p.threshold_rad, ref.threshold_rad));
    CHECK((p.residual_rad > p.threshold_rad) == (ref.residual_rad > ref.threshold_rad));
    CHECK(p.Isolate() == ref.joint);
    if (ref.residual_rad > ref.threshold_rad) {
      ++tripped;
      if (kind == 2) {  // a jump of 0.01 rad is named
        CHECK(p.Isolate() == m);
        named += p.Isolate() == m;
      }
    }
  }
  INFO(windows << " windows, " << tripped << " tripped, " << named << " named");
  CHECK(windows > 300);
  CHECK(tripped > 100);
  CHECK(named > 80);
}

TEST_CASE("EncoderParity: a consistent motion leaves a residual at rounding and linearisation level",
          "[tick][monitor]") {
  const rapr::robot::RobotKinematics kin(rapr::test::Rapr9());
  std::mt19937 rng(5);
  int n = 0;
  for (int t = 0; t < 50; ++t) {
    Window w;
    if (!MakeWindow(kin, rng, 0.5, 20, &w)) continue;
    ++n;
    EncoderParity p;
    REQUIRE(p.Evaluate(w.J_now, w.J_old, w.q_now - w.q_old, 2e-4, 0.1));
    CHECK(p.residual_rad < p.threshold_rad);
    // r is orthogonal to the columns of Jm.
    CHECK((p.Jm.transpose() * p.r).norm() <= 1e-12 * (w.q_now - w.q_old).norm() + 1e-15);
  }
  CHECK(n > 40);
}

TEST_CASE("EncoderParity's dot products: the packet forms equal the scalar one and Eigen's dot",
          "[tick][monitor]") {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int t = 0; t < 1000; ++t) {
    Vector9d a, a1, b, b1;
    for (int i = 0; i < 9; ++i) {
      a[i] = n(rng) * std::pow(10.0, t % 5 - 2);
      a1[i] = n(rng);
      b[i] = n(rng);
      b1[i] = n(rng) * 1e-3;
    }
    // The same products and sums in the same order: equal up to a contraction into fused
    // multiply-adds that a compiler may make in the scalar form on a target with FMA.
    const double scale = a.cwiseAbs().dot(b.cwiseAbs()), scale1 = a1.cwiseAbs().dot(b1.cwiseAbs());
    const double d = EncoderParity::Dot9(a.data(), b.data());
    CHECK(std::abs(d - EncoderParity::Dot9Scalar(a.data(), b.data())) <= 1e-15 * scale);
    CHECK(std::abs(d - a.dot(b)) <= 1e-15 * scale);
    double two[2];
    EncoderParity::Dot9x2(a.data(), a1.data(), b.data(), b1.data(), two);
    CHECK(two[0] == d);
    CHECK(std::abs(two[1] - a1.dot(b1)) <= 1e-15 * scale1);
    EncoderParity::Dot9x2(a.data(), a1.data(), b.data(), two);
    CHECK(two[0] == d);
    CHECK(std::abs(two[1] - a1.dot(b)) <= 1e-15 * a1.cwiseAbs().dot(b.cwiseAbs()));
  }
}

TEST_CASE("EncoderParity's residual and linearisation pass equals the Eigen products",
          "[tick][monitor]") {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int t = 0; t < 200; ++t) {
    Matrix96d Jn, Jo;
    Vector9d dq;
    Vector6d dx;
    for (int i = 0; i < 54; ++i) {
      Jn.data()[i] = n(rng);
      Jo.data()[i] = Jn.data()[i] + 1e-2 * n(rng);
    }
    for (int i = 0; i < 9; ++i) dq[i] = n(rng);
    for (int i = 0; i < 6; ++i) dx[i] = n(rng);
    EncoderParity p;
    p.Jm = (Jn + Jo) * 0.5;
    Vector9d r, lin;
    p.ResidualAndLinearisation(Jn.data(), Jo.data(), dq.data(), dx.data(), r.data(), lin.data());
    Vector9d r_ref = dq;
    r_ref.noalias() -= p.Jm * dx;
    Matrix96d dJ = Jn - Jo;
    const Vector9d lin_ref = dJ * dx;
    for (int i = 0; i < 9; ++i) {
      INFO("trial " << t << " row " << i);
      const double sr = p.Jm.row(i).cwiseAbs().dot(dx.cwiseAbs()) + std::abs(dq[i]);
      const double sl = dJ.row(i).cwiseAbs().dot(dx.cwiseAbs());
      CHECK(std::abs(r[i] - r_ref[i]) <= 1e-15 * sr);
      CHECK(std::abs(lin[i] - lin_ref[i]) <= 1e-15 * sl);
    }
  }
}
