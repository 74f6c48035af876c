// Dynamics identification from run logs: measured joint angles and applied torques only.
//
//   1. SamplesFromLog: q_meas_<J>_rad, tau_applied_<J>_Nm, time_s of a log (never the truth
//      columns); NaN / missing columns / non-uniform time named by column and line.
//   2. Preprocess: the same zero-phase low-pass (Butterworth, forward-backward) on q and tau;
//      q_dot, q_ddot by central differences of the filtered q; the filter's edges trimmed;
//      decimated.
//   3. FitDynamics: the regressor (dynamics_regressor.h) per sample, rows whitened into
//   joint-torque
//      units (r_tau = J (J^T J)^-1 r, so |r_tau|^2 = r^T (J^T J)^-1 r: N m, comparable across
//      rows), the identifiable base set (IdentifiableSubset), then FitLinear (Ceres).
#pragma once

#include <string>
#include <vector>

#include "hil/fit/dynamics_regressor.h"
#include "hil/fit/least_squares.h"

namespace rapr::fit {

/// A log that cannot be fitted. what() names the file and the column and/or line (the CSV line:
/// row 0 is line 2) or says what is missing (too short, unexciting).
class FitInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JointSamples {
  std::string source;  ///< the log file, for messages
  std::vector<double> time_s;
  std::vector<robot::Vector9d> q_rad;   ///< measured (encoder) angles
  std::vector<robot::Vector9d> tau_Nm;  ///< the drives' applied torques
};

/// Columns by name, as rapr::sim::LogTable gives them (kept free of rapr::sim here).
struct ColumnSource {
  std::string path;
  const std::vector<std::string>* names = nullptr;
  const std::vector<std::vector<double>>* columns = nullptr;
};

/// @throws FitInputError: a missing column (named), a non-finite value (column and line), time not
///         strictly increasing or not uniform within 1 % (line).
JointSamples SamplesFromColumns(const ColumnSource& log, const std::array<std::string, 9>& joints);

struct PreprocessOptions {
  double cutoff_hz = 20;      ///< Butterworth low-pass of q (4th order, forward and backward)
  double tau_cutoff_hz = 20;  ///< the same on tau (0: tau unfiltered)
  double trim_s = 0.25;       ///< dropped at each end (filter and differentiation edges)
  int decimate = 8;           ///< keep every n-th sample after filtering (2 kHz -> 250 Hz)
  double min_duration_s = 2;  ///< after trimming; shorter is "too short"
};

struct ProcessedSamples {
  std::string source;
  double period_s = 0;
  std::vector<double> time_s;
  std::vector<robot::Vector9d> q, qd, qdd, tau;
};

/// @throws FitInputError when the log is too short for the filter and trim.
ProcessedSamples Preprocess(const JointSamples& in, const PreprocessOptions& o);

/// Zero-phase 4th-order Butterworth low-pass of a uniformly sampled signal (odd-reflection
/// padding).
std::vector<double> FiltFilt(const std::vector<double>& x, double cutoff_hz, double period_s);

struct DynamicsFitOptions {
  PreprocessOptions preprocess;
  FitOptions solver;
  double smooth_sign_velocity_rad_per_s = 0.005;  ///< Coulomb tanh(q_dot / v_s); see README
  bool fit_torque_offsets = true;
  double identifiability_tolerance = 1e-4;  ///< IdentifiableSubset's
  /// Below this condition number of the kept columns (scaled) the log is exciting enough; above,
  /// or when a platform / joint-side / friction parameter is unidentifiable, FitInputError.
  double max_condition_number = 1e5;
};

struct DynamicsFit {
  std::vector<std::string> names;
  Eigen::VectorXd nominal, fitted, sigma;  ///< theta; fitted = nominal for dropped parameters
  Identifiability identifiability;
  FitResult result;
  int samples = 0;
  double torque_rms_Nm = 0;          ///< whitened residual, per joint, on the fit data
  double torque_rms_nominal_Nm = 0;  ///< the same with the nominal theta
  std::vector<std::string> sources;
};

/// Builds the whitened rows of `data` (A, b); skips samples where the regressor fails.
void BuildRows(const DynamicsRegressor& reg, const std::vector<ProcessedSamples>& data,
               Eigen::MatrixXd* A, Eigen::VectorXd* b, int* samples);

/// Fits theta. `nominal` supplies the geometry, the initial theta and the values of the
/// unidentifiable parameters.
/// @throws FitInputError on too few samples or an unexciting trajectory (names the parameters).
DynamicsFit FitDynamics(const robot::RobotDescription& nominal,
                        const std::vector<ProcessedSamples>& data, const DynamicsFitOptions& o);

/// Per-joint RMS torque of `theta` on `data` (whitened residual), N m.
double TorqueRms(const DynamicsRegressor& reg, const std::vector<ProcessedSamples>& data,
                 const Eigen::VectorXd& theta);

}  // namespace rapr::fit
