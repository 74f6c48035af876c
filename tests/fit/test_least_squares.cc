// rapr::fit's least squares on Ceres: exact recovery, bounds, held parameters, robust loss, the
// covariance against the closed form, and the identifiable subset of a rank-deficient matrix.
#include <catch2/catch.hpp>

#include <Eigen/LU>
#include <random>

#include "hil/fit/least_squares.h"

using namespace rapr::fit;

namespace {
std::vector<ParameterSpec> Specs(int p) {
  std::vector<ParameterSpec> s(p);
  for (int k = 0; k < p; ++k) s[k].name = "x" + std::to_string(k);
  return s;
}
}  // namespace

TEST_CASE("FitLinear recovers x and its covariance equals sigma^2 (A^T A)^-1", "[least_squares]") {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0, 1);
  const int m = 600, p = 4;
  Eigen::MatrixXd A(m, p);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < p; ++j) A(i, j) = n01(rng) * (j + 1);
  Eigen::VectorXd x(p);
  x << 1.5, -2, 0.25, 4;
  Eigen::VectorXd noise(m);
  for (int i = 0; i < m; ++i) noise[i] = 0.01 * n01(rng);
  SECTION("noise-free: exact") {
    auto r = FitLinear(A, A * x, Specs(p));
    REQUIRE(r.IsSolutionUsable());
    CHECK(r.termination_type == ceres::CONVERGENCE);
    CHECK((r.x - x).norm() < 1e-10);
    CHECK(r.residual_rms < 1e-10);
  }
  SECTION("noisy: sigma from ceres::Covariance equals the closed form") {
    auto r = FitLinear(A, A * x + noise, Specs(p));
    REQUIRE(r.covariance_ok);
    CHECK(r.covariance_algorithm == "SPARSE_QR");
    const Eigen::VectorXd e = A * r.x - (A * x + noise);
    const double s2 = e.squaredNorm() / (m - p);
    const Eigen::MatrixXd C = s2 * (A.transpose() * A).inverse();
    for (int k = 0; k < p; ++k) CHECK(r.sigma[k] == Approx(std::sqrt(C(k, k))).epsilon(1e-6));
    CHECK(r.correlation(0, 1) == Approx(C(0, 1) / std::sqrt(C(0, 0) * C(1, 1))).margin(1e-6));
    // Every row handed to Ceres (no QR compression): the same solution and sigma.
    FitOptions full;
    full.compress = false;
    auto rf = FitLinear(A, A * x + noise, Specs(p), full);
    REQUIRE(rf.covariance_ok);
    CHECK((rf.x - r.x).norm() < 1e-10);
    for (int k = 0; k < p; ++k) CHECK(rf.sigma[k] == Approx(r.sigma[k]).epsilon(1e-8));
    // The estimate is within 5 sigma of the truth.
    for (int k = 0; k < p; ++k) CHECK(std::abs(r.x[k] - x[k]) < 5 * r.sigma[k]);
  }
  SECTION("a bound holds and a held parameter stays") {
    auto s = Specs(p);
    s[1].lower = -1;
    s[1].initial = 0;
    s[3].fixed = true;
    s[3].initial = 3;
    auto r = FitLinear(A, A * x, s);
    REQUIRE(r.IsSolutionUsable());
    CHECK(r.x[1] >= -1 - 1e-12);
    CHECK(r.x[1] == Approx(-1).margin(1e-9));  // active
    CHECK(r.x[3] == 3);
    CHECK(r.sigma[3] == 0);
    CHECK(r.num_free == 3);
  }
  SECTION("a robust loss resists outliers that pull plain least squares away") {
    Eigen::VectorXd b = A * x + noise;
    for (int i = 0; i < m; i += 20) b[i] += 50;
    auto plain = FitLinear(A, b, Specs(p));
    FitOptions o;
    o.loss = RobustLoss::kCauchy;
    o.loss_scale = 0.05;
    o.rows_per_block = 1;
    auto robust = FitLinear(A, b, Specs(p), o);
    REQUIRE(robust.IsSolutionUsable());
    CHECK((robust.x - x).norm() < 0.05);
    CHECK((plain.x - x).norm() > 10 * (robust.x - x).norm());
  }
  SECTION("bad input is refused") {
    CHECK_THROWS_AS(FitLinear(A, Eigen::VectorXd(3), Specs(p)), std::invalid_argument);
    Eigen::MatrixXd B = A;
    B(3, 2) = std::nan("");
    CHECK_THROWS_AS(FitLinear(B, A * x, Specs(p)), std::invalid_argument);
    auto s = Specs(p);
    s[0].lower = 1;
    s[0].upper = 0;
    CHECK_THROWS_AS(FitLinear(A, A * x, s), std::invalid_argument);
  }
}

TEST_CASE("IdentifiableSubset finds the rank and the combinations of a rank-deficient matrix",
          "[least_squares]") {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0, 1);
  const int m = 200;
  Eigen::MatrixXd A(m, 5);
  for (int i = 0; i < m; ++i) {
    A(i, 0) = n01(rng);
    A(i, 1) = n01(rng);
    A(i, 3) = n01(rng);
  }
  A.col(2) = 2 * A.col(0) - 0.5 * A.col(1);  // dependent
  A.col(4).setZero();                        // invisible
  auto id = IdentifiableSubset(A, {0, 1, 2, 3, 4});
  CHECK(id.rank == 3);
  CHECK((id.kept == std::vector<int>{0, 1, 3}));
  CHECK((id.dropped == std::vector<int>{2, 4}));
  REQUIRE(id.beta.size() == 2);
  CHECK(id.beta[0][0] == Approx(2));
  CHECK(id.beta[0][1] == Approx(-0.5));
  CHECK(id.beta[0][2] == Approx(0).margin(1e-12));
  CHECK(id.singular_values.size() == 5);
  CHECK(id.singular_values[3] < 1e-6 * id.singular_values[0]);
  // The priority decides which of a dependent pair is kept.
  auto id2 = IdentifiableSubset(A, {2, 1, 0, 3, 4});
  CHECK((id2.kept == std::vector<int>{2, 1, 3}));
  // A rank-deficient free set: the covariance falls back to DENSE_SVD and still returns.
  std::vector<ParameterSpec> s(4);
  for (int k = 0; k < 4; ++k) s[k].name = "x" + std::to_string(k);
  Eigen::MatrixXd A4 = A.leftCols<4>();
  Eigen::VectorXd b = A4 * Eigen::Vector4d(1, 2, 0, 3);
  auto r = FitLinear(A4, b, s);
  REQUIRE(r.IsSolutionUsable());
  CHECK(r.covariance_algorithm == "DENSE_SVD");
  CHECK((A4 * r.x - b).norm() < 1e-8);
}
