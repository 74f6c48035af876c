// drives/fast_math.h against libm, bit for bit: the per-cycle path uses them instead of std::round,
// std::fmin and std::fmax (issue 13), so the drives' results must not move by one bit.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "drives/encoder.h"
#include "drives/fast_math.h"
#include "drives/sgd7s/motor_model.h"

namespace {
uint64_t Bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
// libm's fmin/fmax through a pointer: GCC expands a direct std::fmin call inline at some call sites
// (that expansion returns the first operand of two equal ones, libm's minsd the second: they differ
// in the sign of fmin(-0.0, +0.0) only). The drives' call sites never compare two zeros (one
// operand is a nonzero bound), so both agree there; FMin/FMax follow libm's.
double (*volatile libm_fmin)(double, double) = &::fmin;
double (*volatile libm_fmax)(double, double) = &::fmax;

std::vector<double> Values() {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> v = {0.0,
                           -0.0,
                           0.5,
                           -0.5,
                           1.5,
                           -1.5,
                           2.5,
                           -2.5,
                           0.49999999999999994,
                           -0.49999999999999994,
                           0.5000000000000001,
                           4503599627370495.5,
                           -4503599627370495.5,
                           4503599627370496.0,
                           9007199254740993.0,
                           1e300,
                           -1e300,
                           5e-324,
                           -5e-324,
                           32767.0,
                           32767.5,
                           -32768.5,
                           2147483647.4,
                           2147483647.5,
                           -2147483648.5,
                           inf,
                           -inf,
                           nan,
                           -nan};
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const double scale = std::ldexp(1.0, static_cast<int>(rng() % 70) - 10);
    v.push_back(u(rng) * scale);
    v.push_back(std::nextafter(std::floor(u(rng) * 1000) + 0.5, (i & 1) ? inf : -inf));
  }
  return v;
}
}  // namespace

TEST_CASE("RoundHalfAway equals std::round bit for bit", "[fast_math]") {
  for (double x : Values()) {
    INFO("x = " << x);
    const double a = rapr::drives::RoundHalfAway(x), b = std::round(x);
    if (std::isnan(b))
      CHECK(std::isnan(a));
    else
      CHECK(Bits(a) == Bits(b));
  }
}

TEST_CASE("RoundClampedToInt equals RoundClamped converted to an integer", "[fast_math]") {
  // The drives' and the master's bounds (0x6077/0x6074, 0x6071, 0x606C).
  const double bounds[3][2] = {{-32768.0, 32767.0}, {-32767.0, 32767.0},
                               {-2147483648.0, 2147483647.0}};
  for (const auto& b : bounds) {
    for (double x : Values()) {
      INFO("x = " << x << ", bounds " << b[0] << ", " << b[1]);
      CHECK(rapr::drives::RoundClampedToInt(x, b[0], b[1]) ==
            static_cast<int64_t>(rapr::drives::RoundClamped(x, b[0], b[1])));
    }
  }
}

TEST_CASE("MotorModel::Counts equals EncoderQuantiser::Counts (std::floor)", "[fast_math]") {
  const rapr::drives::MotorModel m{rapr::drives::MotorConfig{}};
  const rapr::drives::EncoderQuantiser q{m.config().encoder_bits_per_turn};
  for (double x : Values()) {
    // Angles whose counts are the special values, and the values as angles.
    for (double a : {x / m.counts_per_rad(), x, x * 1e-6}) {
      INFO("angle = " << a);
      CHECK(m.Counts(a) == q.Counts(a));
    }
  }
  for (double c : {9.0e18, -9.0e18, 8.999999999999999e18, -8.999999999999999e18}) {
    const double a = c / m.counts_per_rad();
    INFO("counts = " << c);
    CHECK(m.Counts(a) == q.Counts(a));
  }
}

TEST_CASE("FMin and FMax equal std::fmin and std::fmax bit for bit", "[fast_math]") {
  const std::vector<double> v = Values();
  for (size_t i = 0; i + 1 < v.size(); i += (i < 64 ? 1 : 3)) {  // all the special values
    for (size_t j : {i + 1, (i * 7919) % v.size(), size_t{0}, size_t{1}, size_t{27}}) {
      const double a = v[i], b = v[j];
      INFO("a = " << a << ", b = " << b);
      const double mn = rapr::drives::FMin(a, b), mx = rapr::drives::FMax(a, b);
      const double smn = libm_fmin(a, b), smx = libm_fmax(a, b);
      if (std::isnan(smn))
        CHECK(std::isnan(mn));
      else
        CHECK(Bits(mn) == Bits(smn));
      if (std::isnan(smx))
        CHECK(std::isnan(mx));
      else
        CHECK(Bits(mx) == Bits(smx));
    }
  }
  // The signed zeros both ways round.
  volatile double pz = 0.0, nz = -0.0;
  CHECK(Bits(rapr::drives::FMin(nz, pz)) == Bits(libm_fmin(nz, pz)));
  CHECK(Bits(rapr::drives::FMin(pz, nz)) == Bits(libm_fmin(pz, nz)));
  CHECK(Bits(rapr::drives::FMax(nz, pz)) == Bits(libm_fmax(nz, pz)));
  CHECK(Bits(rapr::drives::FMax(pz, nz)) == Bits(libm_fmax(pz, nz)));
}

TEST_CASE("Pow2 equals std::ldexp(1.0, n) bit for bit", "[fast_math]") {
  // Through a pointer, so that the comparison is with libm's ldexp, not a folded constant.
  double (*volatile libm_ldexp)(double, int) = &std::ldexp;
  for (int n = -1100; n <= 1100; ++n) {
    INFO("n = " << n);
    CHECK(Bits(rapr::drives::Pow2(n)) == Bits(libm_ldexp(1.0, n)));
  }
  // What the encoders use it for: 2^20 counts per turn.
  CHECK(rapr::drives::EncoderQuantiser{20}.counts_per_motor_rad() ==
        libm_ldexp(1.0, 20) / (2 * M_PI));
}
