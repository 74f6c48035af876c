// Kinematic calibration (`rapr fit kinematics`): the encoder zero offsets and, where identifiable,
// the leg lengths (distal link l_d, rods rho_2, rho_3 of every leg) from logged encoder angles and
// an external measurement of the platform's pose (a laser tracker; in the bench the plant's true
// pose with seeded Gaussian noise, 20 um per axis and 0.01 deg per axis by default).
//
// Model: q = q_enc + delta (q_enc = the encoder angle without any offset, delta = the robot file's
// encoder_zero_offset_rad), pose = FK(q; l_d, rho) with the closed-form FK of eqs. (2)-(3)
// (plugin/robot/kinematics.h), written here once more templated on the scalar so that
// ceres::AutoDiffCostFunction differentiates it (tested equal to RobotKinematics to 1e-12).
// Residual per pose (6): [(p - p_meas) / sigma_p; rotvec(R_meas^T R) / sigma_theta], i.e. whitened
// by the tracker's noise, so the covariance is (J^T J)^-1 with no rescaling; the reduced chi^2
// (sum r^2 / (n - p), ~1 when the model and the noise are right) is reported. Identifiability: the
// SVD of the whitened Jacobian at the nominal (IdentifiableSubset); columns that are combinations
// of others are held at their nominal value.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hil/fit/least_squares.h"
#include "plugin/robot/kinematics.h"

namespace rapr::fit {

struct PoseSample {
  robot::Vector9d q_encoder_rad = robot::Vector9d::Zero();  ///< joint angles without offsets
  robot::Pose measured;                                     ///< the tracker's pose
};

struct TrackerNoise {
  double sigma_position_m = 20e-6;
  double sigma_angle_rad = 0.01 * M_PI / 180;
  uint64_t seed = 1;
};

/// `truth` with seeded Gaussian noise: sigma_position per axis, a rotation vector with
/// sigma_angle per axis applied on the left.
robot::Pose NoisyMeasurement(const robot::Pose& truth, const TrackerNoise& noise,
                             uint64_t sample_index);

struct KinematicsFitOptions {
  bool fit_lengths = true;  ///< l_d, rho_2, rho_3 of every leg besides the offsets
  TrackerNoise noise;       ///< the residuals' whitening (sigma_*)
  int max_iterations = 50;
  double identifiability_tolerance = 1e-6;
};

/// Parameters: 0..8 the encoder offsets (robot joint order), 9..17 per leg l_d, rho_2, rho_3.
constexpr int kNumKinematicParameters = 18;

struct KinematicsFit {
  std::vector<std::string> names;
  Eigen::VectorXd nominal, fitted, sigma;  ///< sigma 0 for held parameters
  Eigen::MatrixXd correlation;
  std::vector<bool> held;
  Identifiability identifiability;
  std::string termination, message;
  bool usable = false;
  int iterations = 0, samples = 0;
  double reduced_chi2 = 0;
};

struct PoseErrors {
  double position_rms_m = 0, position_max_m = 0, angle_rms_rad = 0, angle_max_rad = 0;
  int samples = 0;
};

/// The parameter vector of a robot description (its offsets and lengths).
Eigen::VectorXd KinematicParametersOf(const robot::RobotDescription& d);
/// `d` with the parameters of x written in (offsets, lengths).
robot::RobotDescription WithKinematicParameters(const robot::RobotDescription& d,
                                                const Eigen::VectorXd& x);
std::vector<std::string> KinematicParameterNames(const robot::RobotDescription& d);

/// FK of q_encoder + offsets against the measurement, with the parameters of `d` (offsets
/// included).
PoseErrors PoseErrorsOf(const robot::RobotDescription& d, const std::vector<PoseSample>& samples);

/// The templated FK with the parameters of x (what the fit differentiates); false when a leg does
/// not assemble.
bool ForwardKinematicsWith(const robot::RobotDescription& d, const Eigen::VectorXd& x,
                           const robot::Vector9d& q_encoder_rad, robot::Pose* pose);

/// @throws std::invalid_argument with fewer than 4 samples, or a sample whose FK fails at the
///         nominal.
KinematicsFit FitKinematics(const robot::RobotDescription& nominal,
                            const std::vector<PoseSample>& samples,
                            const KinematicsFitOptions& options);

}  // namespace rapr::fit
