// Kinematic calibration (hil/fit/kinematics_fit.h): the templated FK equals the robot model's, a
// noise-free synthetic set is fitted back exactly, a set with the tracker's noise gives the truth
// within a few sigma and a smaller pose error on held-out poses; too few poses is refused.
#include <catch2/catch.hpp>

#include <random>

#include "hil/fit/kinematics_fit.h"
#include "tests/common/robot_test_util.h"

using namespace rapr;

namespace {

const robot::RobotDescription& AsBuilt() {
  static const auto d = robot::LoadRobotDescription(std::string(RAPR_SOURCE_DIR) +
                                                    "/scenes/robot/asbuilt/rapr9_asbuilt.yaml");
  return d;
}

// The as-built robot (its encoder offsets) with leg lengths off by up to 0.6 mm.
robot::RobotDescription Truth() {
  robot::RobotDescription d = AsBuilt();
  const double dl[9] = {0.4e-3, -0.3e-3, 0.5e-3, -0.6e-3, 0.2e-3, 0.3e-3, 0.1e-3, -0.4e-3, 0.6e-3};
  for (int i = 0; i < 3; ++i) {
    d.legs[i].distal_link_length_m += dl[3 * i];
    d.legs[i].rod_length_m[0] += dl[3 * i + 1];
    d.legs[i].rod_length_m[1] += dl[3 * i + 2];
  }
  return d;
}

// Poses near home reached by the truth: the encoders read q - offset, the tracker sees the pose.
std::vector<fit::PoseSample> Samples(const robot::RobotDescription& truth, int n, uint32_t seed,
                                     const fit::TrackerNoise* noise) {
  robot::RobotKinematics kin(truth);
  std::mt19937 rng(seed);
  std::vector<fit::PoseSample> out;
  while (static_cast<int>(out.size()) < n) {
    robot::Pose x;
    robot::Vector9d q;
    REQUIRE(test::RandomReachablePose(kin, rng, &x, &q, 0.8, 0.12));
    fit::PoseSample s;
    for (int k = 0; k < 9; ++k)
      s.q_encoder_rad[k] = q[k] - truth.legs[k / 3].joints[k % 3].encoder_zero_offset_rad;
    s.measured = noise ? fit::NoisyMeasurement(x, *noise, out.size()) : x;
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST_CASE("kinematic calibration: the templated FK is the robot model's", "[kinematics_fit]") {
  const robot::RobotDescription d = Truth();
  robot::RobotKinematics kin(d);
  const Eigen::VectorXd x = fit::KinematicParametersOf(d);
  for (const auto& s : Samples(d, 20, 3, nullptr)) {
    robot::Vector9d q = s.q_encoder_rad;
    for (int k = 0; k < 9; ++k) q[k] += x[k];
    robot::Pose a, b;
    REQUIRE(kin.ForwardKinematics(q, &a));
    REQUIRE(fit::ForwardKinematicsWith(d, x, s.q_encoder_rad, &b));
    CHECK((a.p_WP_W - b.p_WP_W).norm() < 1e-12);
    CHECK((a.R_WB - b.R_WB).norm() < 1e-12);
    CHECK((a.p_WP_W - s.measured.p_WP_W).norm() < 1e-9);  // and FK inverts the IK
  }
  // Round trip of the parameter vector through a description.
  CHECK((fit::KinematicParametersOf(fit::WithKinematicParameters(test::Rapr9(), x)) - x).norm() ==
        0);
}

TEST_CASE("kinematic calibration: noise-free poses give the offsets and lengths back",
          "[kinematics_fit]") {
  const robot::RobotDescription truth = Truth();
  const auto data = Samples(truth, 60, 5, nullptr);
  fit::KinematicsFitOptions o;
  const fit::KinematicsFit f = fit::FitKinematics(test::Rapr9(), data, o);
  REQUIRE(f.usable);
  INFO(f.message);
  CHECK(f.identifiability.rank == fit::kNumKinematicParameters);
  const Eigen::VectorXd xt = fit::KinematicParametersOf(truth);
  CHECK((f.fitted - xt).cwiseAbs().maxCoeff() < 1e-9);
  // The nominal is far off (mrad offsets, sub-mm lengths): the fit really moved.
  CHECK((f.nominal - xt).cwiseAbs().maxCoeff() > 1e-3);
  CHECK(fit::PoseErrorsOf(fit::WithKinematicParameters(test::Rapr9(), f.fitted), data)
            .position_max_m < 1e-9);
}

TEST_CASE("kinematic calibration: tracker noise, truth within 4 sigma, held-out error drops",
          "[kinematics_fit]") {
  const robot::RobotDescription truth = Truth();
  fit::TrackerNoise noise;  // 20 um, 0.01 deg
  const auto data = Samples(truth, 200, 7, &noise);
  noise.seed = 99;
  const auto held_out = Samples(truth, 100, 8, &noise);
  fit::KinematicsFitOptions o;
  o.noise = noise;
  const fit::KinematicsFit f = fit::FitKinematics(test::Rapr9(), data, o);
  REQUIRE(f.usable);
  const Eigen::VectorXd xt = fit::KinematicParametersOf(truth);
  for (int c = 0; c < fit::kNumKinematicParameters; ++c) {
    INFO(f.names[c] << " fitted " << f.fitted[c] << " truth " << xt[c] << " sigma " << f.sigma[c]);
    REQUIRE(f.sigma[c] > 0);
    CHECK(std::abs(f.fitted[c] - xt[c]) < 4 * f.sigma[c]);
  }
  // The residuals are whitened by the true noise: reduced chi^2 ~ 1.
  CHECK(f.reduced_chi2 == Approx(1.0).margin(0.15));
  const auto before = fit::PoseErrorsOf(test::Rapr9(), held_out);
  const auto after =
      fit::PoseErrorsOf(fit::WithKinematicParameters(test::Rapr9(), f.fitted), held_out);
  std::printf("[kinematics_fit] held-out pose error RMS %.1f um / %.4f deg -> %.1f um / %.4f deg\n",
              before.position_rms_m * 1e6, before.angle_rms_rad * 180 / M_PI,
              after.position_rms_m * 1e6, after.angle_rms_rad * 180 / M_PI);
  CHECK(before.position_rms_m > 200e-6);
  CHECK(after.position_rms_m < 40e-6);  // the tracker's noise (20 um per axis = 35 um in 3D)
  // Offsets only: the lengths stay nominal (held).
  o.fit_lengths = false;
  const fit::KinematicsFit g = fit::FitKinematics(test::Rapr9(), data, o);
  for (int c = 9; c < fit::kNumKinematicParameters; ++c) CHECK(g.fitted[c] == g.nominal[c]);
  CHECK(g.identifiability.rank == 9);
}

TEST_CASE("kinematic calibration: too few poses is an error", "[kinematics_fit]") {
  const auto data = Samples(Truth(), 3, 9, nullptr);
  CHECK_THROWS_AS(fit::FitKinematics(test::Rapr9(), data, {}), std::invalid_argument);
}
