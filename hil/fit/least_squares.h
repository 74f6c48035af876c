// rapr::fit — the project's one fitting library, on Ceres 2.1 (Debian's libceres-dev).
//
// Two entry points:
//  * FitLinear: A x = b in the least-squares sense, the model linear in x (identification
//    regressors). Residual blocks of rows with ANALYTIC Jacobians (the rows of A), per-parameter
//    bounds, parameters held at their initial value (ceres::SubsetManifold), an optional robust
//    loss, and the covariance of the free parameters from ceres::Covariance (SPARSE_QR, DENSE_SVD
//    when the free columns are rank-deficient).
//
// Identifiability: IdentifiableSubset() picks, in a priority order, the columns of A that are
// linearly independent (rank from the SVD of the column-scaled A) and expresses each dropped column
// as a combination of the kept ones: what the kept parameters really estimate.
#pragma once

#include <ceres/types.h>  // TerminationType only: ceres.h brings glog, whose CHECK clashes with Catch

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace rapr::fit {

struct ParameterSpec {
  std::string name;
  double initial = 0;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool fixed = false;  ///< held at `initial` (not identifiable, or known)
};

enum class RobustLoss { kNone, kHuber, kCauchy };

struct FitOptions {
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 1.0;  ///< residual scale of the robust loss (units of b)
  int max_iterations = 50;
  double function_tolerance = 1e-14;
  double gradient_tolerance = 1e-16;
  double parameter_tolerance = 1e-14;
  bool compute_covariance = true;
  /// A free column set whose smallest singular value (of the column-scaled matrix, from its Gram
  /// matrix: floor ~1e-8) is below this times the largest is rank-deficient: covariance by
  /// DENSE_SVD with that reciprocal condition.
  double rank_tolerance = 1e-7;
  int rows_per_block = 6;  ///< rows of A per residual block (6 = one sample of the regressor)
  /// Without a robust loss, hand Ceres the thin-QR-compressed problem (R x = Q^T b, p rows): same
  /// solution and covariance, a fraction of the time for long logs. Off: every row is a residual.
  bool compress = true;
};

struct FitResult {
  std::vector<std::string> names;
  Eigen::VectorXd x;            ///< all parameters (fixed ones at their initial value)
  Eigen::VectorXd sigma;        ///< standard deviations (0 for fixed, NaN when unavailable)
  Eigen::MatrixXd correlation;  ///< of all parameters (rows/cols of fixed ones are 0)
  ceres::TerminationType termination_type = ceres::FAILURE;
  std::string message;                      ///< Ceres' summary message
  std::string brief_report;                 ///< Summary::BriefReport()
  bool solution_usable = false;             ///< Summary::IsSolutionUsable()
  double initial_cost = 0, final_cost = 0;  ///< Ceres' cost: 1/2 sum rho(r^2)
  int iterations = 0;
  int num_residuals = 0;
  int num_free = 0;
  double residual_rms = 0;    ///< sqrt(mean r^2) at the solution (no loss applied)
  double residual_sigma = 0;  ///< sqrt(sum r^2 / (rows - free)), the noise estimate
  bool covariance_ok = false;
  std::string covariance_algorithm;  ///< "SPARSE_QR" or "DENSE_SVD"
  double solve_time_s = 0, covariance_time_s = 0;

  bool IsSolutionUsable() const { return solution_usable; }
};

/// Least squares A x = b (rows weighted equally; scale rows beforehand for weights).
/// @throws std::invalid_argument on mismatched sizes, non-finite entries, bad bounds
///         (lower > upper, an initial value outside them) or no free parameter.
FitResult FitLinear(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                    const std::vector<ParameterSpec>& params, const FitOptions& options = {});

/// The result of IdentifiableSubset.
struct Identifiability {
  int rank = 0;
  double condition_number = 0;      ///< of the column-scaled A (kept columns)
  Eigen::VectorXd singular_values;  ///< of the column-scaled A (all columns), descending
  std::vector<int> kept;            ///< identifiable parameters (a base set)
  std::vector<int> dropped;         ///< linear combinations of the kept ones
  /// For each dropped column j: A_j = A_kept * beta_j (beta_j has |kept| entries). The kept x then
  /// estimate x_kept + beta_j (x_j - x_j,held) for every dropped j.
  std::vector<Eigen::VectorXd> beta;
};

/// Greedy base-parameter selection in `priority` order (all columns when empty): a column is kept
/// when its part orthogonal to the kept ones, relative to its norm, exceeds `tolerance`; zero
/// columns are dropped. Scale-invariant (columns are normalised).
Identifiability IdentifiableSubset(const Eigen::MatrixXd& A, const std::vector<int>& priority = {},
                                   double tolerance = 1e-6);

/// Ceres' name of a termination type.
std::string TerminationName(ceres::TerminationType t);

}  // namespace rapr::fit
