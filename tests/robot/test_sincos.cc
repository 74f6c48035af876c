// SinCos / SinCos9 (plugin/robot/sincos.h): within 1 ulp of glibc's sin and cos over the joint
// range, near multiples of pi/2 and up to the 2^19 limit; std::sin/std::cos beyond and for NaN and
// Inf; SinCos9 bitwise nine SinCos; the crank tips against the paper's form with std::cos/sin.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "plugin/robot/kinematics.h"
#include "plugin/robot/sincos.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;

namespace {

// |a - b| in units of the last place of b (b finite); 0 when equal (also +0 vs -0).
double UlpError(double a, double b) {
  if (a == b) return 0.0;
  const double ulp = std::nextafter(std::abs(b), std::numeric_limits<double>::infinity()) -
                     std::abs(b);
  return std::abs(a - b) / ulp;
}

bool BitwiseEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Worst {
  double sin_ulp = 0, cos_ulp = 0;
  double at_sin = 0, at_cos = 0;
  void Check(double x) {
    double s, c;
    SinCos(x, &s, &c);
    const double es = UlpError(s, std::sin(x)), ec = UlpError(c, std::cos(x));
    if (es > sin_ulp) sin_ulp = es, at_sin = x;
    if (ec > cos_ulp) cos_ulp = ec, at_cos = x;
  }
};

}  // namespace

TEST_CASE("SinCos is within 1 ulp of glibc's sin and cos up to |x| = 2^19", "[sincos]") {
  Worst w;
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> joint(-4 * M_PI, 4 * M_PI), wide(-0x1p19, 0x1p19);
  for (int i = 0; i < 300000; ++i) w.Check(joint(rng));
  for (int i = 0; i < 20000; ++i) w.Check(wide(rng));
  // Near multiples of pi/2 (the reduced argument cancels to a few ulp of x), the quadrant
  // boundaries at odd multiples of pi/4, tiny and signed-zero arguments.
  for (int k = -200; k <= 200; ++k)
    for (const double base : {k * M_PI / 2, k * M_PI / 2 + M_PI / 4}) {
      double lo = base, hi = base;
      for (int j = 0; j < 40; ++j) {
        w.Check(lo = std::nextafter(lo, -1e300));
        w.Check(hi = std::nextafter(hi, 1e300));
      }
      w.Check(base);
    }
  for (const double x : {0.0, -0.0, 1e-300, -1e-300, 1e-20, 0x1p-27, 0x1p19, -0x1p19})
    w.Check(x);
  INFO("worst sin " << w.sin_ulp << " ulp at " << w.at_sin << ", cos " << w.cos_ulp
                    << " ulp at " << w.at_cos);
  CHECK(w.sin_ulp <= 1.0);
  CHECK(w.cos_ulp <= 1.0);
  // sin(-0) is +0 here (glibc: -0; sincos.h says so), cos(+-0) is 1.
  double s, c;
  SinCos(-0.0, &s, &c);
  CHECK(s == 0.0);
  CHECK(c == 1.0);
}

TEST_CASE("SinCos beyond 2^19 and for NaN or Inf is std::sin and std::cos", "[sincos]") {
  for (const double x : {0x1p19 * 1.5, -1e7, 1e300, std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    double s, c;
    SinCos(x, &s, &c);
    if (std::isfinite(x)) {
      CHECK(BitwiseEqual(s, std::sin(x)));
      CHECK(BitwiseEqual(c, std::cos(x)));
    } else {
      CHECK(std::isnan(s));
      CHECK(std::isnan(c));
    }
  }
}

TEST_CASE("SinCos9 is bitwise nine SinCos calls, fallback packets included", "[sincos]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> joint(-7.0, 7.0);
  std::uniform_int_distribution<int> slot(0, 8);
  const double odd[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(), 1e7, -0.0, 0x1p19};
  int mismatches = 0;
  for (int it = 0; it < 20000; ++it) {
    double x[9], s[9], c[9];
    for (double& v : x) v = joint(rng);
    if (it % 5 == 0) x[slot(rng)] = odd[(it / 5) % 5];
    SinCos9(x, s, c);
    for (int k = 0; k < 9; ++k) {
      double s1, c1;
      SinCos(x[k], &s1, &c1);
      mismatches += !BitwiseEqual(s[k], s1) || !BitwiseEqual(c[k], c1);
    }
  }
  CHECK(mismatches == 0);
}

TEST_CASE("crank tips with SinCos match the paper's P_k(q) with std::cos and std::sin",
          "[sincos]") {
  // P_k(q) = A_k + cos q c0_k + sin q (a_k x c0_k): the rotation of the crank about its axis.
  const RobotDescription d = rapr::test::Rapr9();
  const RobotKinematics kin(d);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  double worst_m = 0;
  for (int it = 0; it < 2000; ++it)
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        const double q = angle(rng);
        const CrankJoint& j = d.legs[i].joints[k];
        const Vector3d paper = j.pivot_W_m + std::cos(q) * j.crank_at_zero_W_m +
                               std::sin(q) * j.axis_W.cross(j.crank_at_zero_W_m);
        worst_m = std::max(worst_m, (kin.CrankTip(i, k, q) - paper).norm());
      }
  INFO("worst tip difference " << worst_m << " m");
  CHECK(worst_m < 1e-15);
}
