#include "hil/fit/least_squares.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace rapr::fit {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// n rows of A x - b, Jacobian = those rows of A (the model is linear: analytic, exact).
class RowBlockCost final : public ceres::CostFunction {
 public:
  RowBlockCost(const RowMajor* A, const Eigen::VectorXd* b, int row0, int rows)
      : A_(A), b_(b), row0_(row0) {
    set_num_residuals(rows);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(A->cols()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = num_residuals(), p = static_cast<int>(A_->cols());
    Eigen::Map<const Eigen::VectorXd> x(parameters[0], p);
    Eigen::Map<Eigen::VectorXd> r(residuals, n);
    r.noalias() = A_->middleRows(row0_, n) * x - b_->segment(row0_, n);
    if (jacobians && jacobians[0]) {
      Eigen::Map<RowMajor> J(jacobians[0], n, p);
      J = A_->middleRows(row0_, n);
    }
    return true;
  }

 private:
  const RowMajor* A_;
  const Eigen::VectorXd* b_;
  int row0_;
};

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

}  // namespace

std::string TerminationName(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
      return "CONVERGENCE";
    case ceres::NO_CONVERGENCE:
      return "NO_CONVERGENCE";
    case ceres::FAILURE:
      return "FAILURE";
    case ceres::USER_SUCCESS:
      return "USER_SUCCESS";
    case ceres::USER_FAILURE:
      return "USER_FAILURE";
  }
  return "UNKNOWN";
}

FitResult FitLinear(const Eigen::MatrixXd& A_in, const Eigen::VectorXd& b_in,
                    const std::vector<ParameterSpec>& params, const FitOptions& o) {
  const int m = static_cast<int>(A_in.rows()), p = static_cast<int>(A_in.cols());
  if (b_in.size() != m || static_cast<int>(params.size()) != p || m == 0 || p == 0)
    throw std::invalid_argument("FitLinear: A, b and the parameter list do not match in size");
  if (!A_in.allFinite() || !b_in.allFinite())
    throw std::invalid_argument("FitLinear: A or b has a non-finite entry");
  if (o.rows_per_block < 1) throw std::invalid_argument("FitLinear: rows_per_block must be >= 1");
  std::vector<int> fixed;
  for (int k = 0; k < p; ++k) {
    const auto& s = params[k];
    if (!(s.lower <= s.upper) || !std::isfinite(s.initial))
      throw std::invalid_argument("FitLinear: parameter '" + s.name +
                                  "': bad bounds or initial value");
    if (s.initial < s.lower || s.initial > s.upper)
      throw std::invalid_argument("FitLinear: parameter '" + s.name +
                                  "': initial value outside its bounds");
    if (s.fixed) fixed.push_back(k);
  }
  if (static_cast<int>(fixed.size()) == p)
    throw std::invalid_argument("FitLinear: every parameter is fixed");

  FitResult res;
  for (const auto& s : params) res.names.push_back(s.name);
  res.num_residuals = m;
  res.num_free = p - static_cast<int>(fixed.size());

  // Without a robust loss the problem min |A x - b|^2 equals min |R x - Q^T b|^2 (A = Q R, thin):
  // Ceres then works on p rows instead of m, with the same solution and the same (J^T J)^-1 for the
  // covariance; the residual statistics below use the full A and b. With a loss, every row stays.
  const bool compress = o.compress && o.loss == RobustLoss::kNone && m > 2 * p;
  RowMajor A;
  Eigen::VectorXd b;
  if (compress) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(A_in);
    A = qr.matrixQR().topRows(p).triangularView<Eigen::Upper>();
    b = (qr.householderQ().transpose() * b_in).head(p);
  } else {
    A = A_in;
    b = b_in;
  }
  const int rows = static_cast<int>(A.rows());
  Eigen::VectorXd x(p);
  for (int k = 0; k < p; ++k) x[k] = params[k].initial;

  std::unique_ptr<ceres::LossFunction> loss;
  if (o.loss == RobustLoss::kHuber) loss = std::make_unique<ceres::HuberLoss>(o.loss_scale);
  if (o.loss == RobustLoss::kCauchy) loss = std::make_unique<ceres::CauchyLoss>(o.loss_scale);

  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (int r0 = 0; r0 < rows; r0 += o.rows_per_block)
    problem.AddResidualBlock(new RowBlockCost(&A, &b, r0, std::min(o.rows_per_block, rows - r0)),
                             loss.get(), x.data());
  if (!fixed.empty()) problem.SetManifold(x.data(), new ceres::SubsetManifold(p, fixed));
  for (int k = 0; k < p; ++k) {
    if (params[k].fixed) continue;
    if (std::isfinite(params[k].lower))
      problem.SetParameterLowerBound(x.data(), k, params[k].lower);
    if (std::isfinite(params[k].upper))
      problem.SetParameterUpperBound(x.data(), k, params[k].upper);
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(so, &problem, &summary);
  res.solve_time_s = Seconds(t0);
  res.termination_type = summary.termination_type;
  res.message = summary.message;
  res.brief_report = summary.BriefReport();
  res.solution_usable = summary.IsSolutionUsable();
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.iterations = static_cast<int>(summary.iterations.size());
  res.x = x;

  const Eigen::VectorXd r = A_in * x - b_in;
  res.residual_rms = std::sqrt(r.squaredNorm() / m);
  const int dof = m - res.num_free;
  res.residual_sigma = dof > 0 ? std::sqrt(r.squaredNorm() / dof) : std::nan("");

  res.sigma = Eigen::VectorXd::Constant(p, std::nan(""));
  res.correlation = Eigen::MatrixXd::Zero(p, p);
  for (int k : fixed) res.sigma[k] = 0;
  if (o.compute_covariance && res.solution_usable) {
    // Rank of the free columns (column-scaled Gram matrix): rank-deficient -> DENSE_SVD.
    std::vector<int> free_idx;
    for (int k = 0; k < p; ++k)
      if (!params[k].fixed) free_idx.push_back(k);
    Eigen::MatrixXd Af(rows, free_idx.size());
    for (size_t c = 0; c < free_idx.size(); ++c) {
      Af.col(c) = A.col(free_idx[c]);
      const double nrm = Af.col(c).norm();
      if (nrm > 0) Af.col(c) /= nrm;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Af.transpose() * Af);
    const Eigen::VectorXd ev = es.eigenvalues().cwiseMax(0).cwiseSqrt();
    const bool deficient = ev.minCoeff() < o.rank_tolerance * ev.maxCoeff();
    ceres::Covariance::Options co;
    co.num_threads = 1;
    if (deficient) {
      co.algorithm_type = ceres::DENSE_SVD;
      co.null_space_rank = -1;
      co.min_reciprocal_condition_number = o.rank_tolerance * o.rank_tolerance;
      res.covariance_algorithm = "DENSE_SVD";
    } else {
      co.algorithm_type = ceres::SPARSE_QR;
      res.covariance_algorithm = "SPARSE_QR";
    }
    auto t1 = std::chrono::steady_clock::now();
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
    if (cov.Compute(blocks, &problem)) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(p, p);
      if (cov.GetCovarianceBlock(x.data(), x.data(), C.data())) {
        // Ceres' covariance assumes unit-variance residuals: scale by the residual variance.
        const double s2 = res.residual_sigma * res.residual_sigma;
        for (int k = 0; k < p; ++k)
          res.sigma[k] = params[k].fixed ? 0 : std::sqrt(std::max(0.0, C(k, k) * s2));
        for (int i = 0; i < p; ++i)
          for (int j = 0; j < p; ++j) {
            const double d = std::sqrt(C(i, i) * C(j, j));
            res.correlation(i, j) = d > 0 ? C(i, j) / d : 0;
          }
        res.covariance_ok = true;
      }
    }
    res.covariance_time_s = Seconds(t1);
  }
  return res;
}

Identifiability IdentifiableSubset(const Eigen::MatrixXd& A, const std::vector<int>& priority_in,
                                   double tol) {
  const int p = static_cast<int>(A.cols());
  std::vector<int> priority = priority_in;
  if (priority.empty())
    for (int k = 0; k < p; ++k) priority.push_back(k);
  Identifiability out;
  Eigen::MatrixXd An(A.rows(), p);
  for (int k = 0; k < p; ++k) {
    const double nrm = A.col(k).norm();
    An.col(k) = nrm > 0 ? Eigen::VectorXd(A.col(k) / nrm) : Eigen::VectorXd(A.col(k));
  }
  {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(An.transpose() * An);
    out.singular_values = es.eigenvalues().cwiseMax(0).cwiseSqrt().reverse();
  }
  double max_norm = 0;
  for (int k = 0; k < p; ++k) max_norm = std::max(max_norm, A.col(k).norm());
  // Greedy modified Gram-Schmidt with one re-orthogonalisation.
  std::vector<Eigen::VectorXd> Q;
  std::vector<bool> seen(p, false);
  for (int k : priority) {
    if (k < 0 || k >= p || seen[k]) continue;
    seen[k] = true;
    Eigen::VectorXd v = An.col(k);
    if (!(A.col(k).norm() > 1e-12 * max_norm)) {
      out.dropped.push_back(k);
      continue;
    }
    for (int pass = 0; pass < 2; ++pass)
      for (const auto& q : Q) v -= q.dot(v) * q;
    if (v.norm() > tol) {
      Q.push_back(v / v.norm());
      out.kept.push_back(k);
    } else {
      out.dropped.push_back(k);
    }
  }
  for (int k = 0; k < p; ++k)
    if (!seen[k]) out.dropped.push_back(k);
  out.rank = static_cast<int>(out.kept.size());
  Eigen::MatrixXd Ak(A.rows(), out.rank);
  for (int c = 0; c < out.rank; ++c) Ak.col(c) = An.col(out.kept[c]);
  {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Ak.transpose() * Ak);
    const Eigen::VectorXd ev = es.eigenvalues().cwiseMax(0).cwiseSqrt();
    out.condition_number = ev.minCoeff() > 0 ? ev.maxCoeff() / ev.minCoeff() : INFINITY;
  }
  Eigen::MatrixXd Akr(A.rows(), out.rank);
  for (int c = 0; c < out.rank; ++c) Akr.col(c) = A.col(out.kept[c]);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Akr);
  for (int j : out.dropped) out.beta.push_back(qr.solve(A.col(j)));
  return out;
}

}  // namespace rapr::fit
