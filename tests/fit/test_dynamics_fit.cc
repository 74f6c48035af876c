// The dynamics fit end to end on a synthetic log made by the model itself (fitted back to 1e-6),
// and bad logs: a missing column, a NaN, too short, an unexciting trajectory.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <functional>

#include "hil/fit/dynamics_fit.h"
#include "tests/common/robot_test_util.h"
#include "tests/fit/synthetic.h"

using namespace rapr;

namespace {
const robot::RobotDescription& AsBuilt() {
  static const auto d = robot::LoadRobotDescription(std::string(RAPR_SOURCE_DIR) +
                                                    "/scenes/robot/asbuilt/rapr9_asbuilt.yaml");
  return d;
}

// The samples as log columns (names as rapr run writes them).
struct Columns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  fit::ColumnSource source() const { return {"synthetic/log.csv", &names, &cols}; }
};
Columns ToColumns(const fit::JointSamples& s, const std::array<std::string, 9>& joints) {
  Columns c;
  c.names.push_back("time_s");
  c.cols.push_back(s.time_s);
  for (const char* what : {"q_meas", "tau_applied", "q_true"})
    for (int k = 0; k < 9; ++k) {
      const std::string w = what;
      c.names.push_back(w + "_" + joints[k] + (w == "tau_applied" ? "_Nm" : "_rad"));
      std::vector<double> v;
      for (size_t r = 0; r < s.time_s.size(); ++r)
        v.push_back(w == "tau_applied" ? s.tau_Nm[r][k] : s.q_rad[r][k]);
      c.cols.push_back(v);
    }
  return c;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const fit::FitInputError& e) {
    return e.what();
  }
  FAIL("no FitInputError");
  return {};
}
}  // namespace

TEST_CASE("a synthetic log made by the model itself is fitted back to 1e-6", "[dynamics_fit]") {
  const auto& nominal = test::Rapr9();
  const auto joints = robot::JointNames(nominal);
  fit::DynamicsRegressor reg(nominal, 0.02);
  Eigen::VectorXd truth = fit::DynamicsParametersOf(AsBuilt());
  for (int k = 0; k < 9; ++k) truth[fit::kTorqueOffset + k] = 0.01 * (k - 4);
  const fit::JointSamples s = test::SyntheticLog(reg, truth, 24.0, 0.0005, 1.6);
  REQUIRE(s.time_s.size() > 40000);
  const Columns c = ToColumns(s, joints);
  const fit::JointSamples read = fit::SamplesFromColumns(c.source(), joints);
  fit::DynamicsFitOptions o;
  o.smooth_sign_velocity_rad_per_s = reg.smooth_sign_velocity();  // the log's model
  o.preprocess.tau_cutoff_hz = 0;  // tau is exact here; see hil/fit/README.md for measured logs
  o.preprocess.cutoff_hz = 60;     // the filter's own attenuation at the motion's 6 Hz: < 1e-9
  const fit::ProcessedSamples p = fit::Preprocess(read, o.preprocess);
  const fit::DynamicsFit f = fit::FitDynamics(nominal, {p}, o);
  REQUIRE(f.result.IsSolutionUsable());
  const auto& id = f.identifiability;
  std::printf(
      "[fit] synthetic: %d samples, rank %d of %d, cond %.3g, %d iterations, torque RMS %.3g N m "
      "(nominal %.3g)\n",
      f.samples, id.rank, fit::kNumDynamicsParameters, id.condition_number, f.result.iterations,
      f.torque_rms_Nm, f.torque_rms_nominal_Nm);
  for (int k : id.dropped)
    std::printf("[fit] synthetic: held (not identifiable): %s\n", f.names[k].c_str());
  // The rank deficiency is structural (hil/fit/README.md): the bars' m0 (3: the cranks' terms), one
  // of I_m / I_A,k, and the bars' m2 (3: a line mass is point masses at its ends plus a cross term,
  // and the point mass at S_i is part of the platform's rigid body).
  CHECK(id.rank == fit::kNumDynamicsParameters - 7);
  for (const char* held :
       {"links.distal.m0_kg", "links.rod2.m0_kg", "links.rod3.m0_kg", "links.distal.m2_kgm2"})
    CHECK(std::find(id.dropped.begin(), id.dropped.end(),
                    std::find(f.names.begin(), f.names.end(), held) - f.names.begin()) !=
          id.dropped.end());
  double worst = 0;
  for (size_t c = 0; c < id.kept.size(); ++c) {
    const int k = id.kept[c];
    double combo = truth[k];
    for (size_t j = 0; j < id.dropped.size(); ++j)
      combo += id.beta[j][c] * (truth[id.dropped[j]] - f.nominal[id.dropped[j]]);
    const double err = std::abs(f.fitted[k] - combo) / std::max(std::abs(combo), 1e-3);
    INFO(f.names[k] << ": fitted " << f.fitted[k] << " truth " << combo);
    CHECK(err < 1e-6);
    worst = std::max(worst, err);
  }
  std::printf("[fit] synthetic: worst relative error of an identifiable parameter %.3g\n", worst);
}

TEST_CASE("bad logs give an error naming the column or the line", "[dynamics_fit]") {
  const auto& nominal = test::Rapr9();
  const auto joints = robot::JointNames(nominal);
  fit::DynamicsRegressor reg(nominal, 0.02);
  const Eigen::VectorXd theta = fit::DynamicsParametersOf(nominal);
  const fit::JointSamples s = test::SyntheticLog(reg, theta, 4.0, 0.0005);
  Columns c = ToColumns(s, joints);
  fit::DynamicsFitOptions o;
  SECTION("missing column") {
    c.names[10] = "renamed";  // tau_applied_q11_Nm
    const std::string e = ErrorOf([&] { fit::SamplesFromColumns(c.source(), joints); });
    CHECK_THAT(e, Catch::Contains("synthetic/log.csv") &&
                      Catch::Contains("no column 'tau_applied_q11_Nm'"));
  }
  SECTION("NaN: column and line") {
    c.cols[5][1234] = std::nan("");  // q_meas_q22_rad, row 1234 = line 1236
    const std::string e = ErrorOf([&] { fit::SamplesFromColumns(c.source(), joints); });
    CHECK_THAT(e, Catch::Contains("synthetic/log.csv:1236") && Catch::Contains("q_meas_q22_rad"));
  }
  SECTION("time not uniform") {
    c.cols[0][300] += 0.0002;
    const std::string e = ErrorOf([&] { fit::SamplesFromColumns(c.source(), joints); });
    CHECK_THAT(e, Catch::Contains("synthetic/log.csv:302") && Catch::Contains("time_s"));
  }
  SECTION("too short") {
    for (auto& col : c.cols) col.resize(2000);  // 1 s
    const auto read = fit::SamplesFromColumns(c.source(), joints);
    const std::string e = ErrorOf([&] { fit::Preprocess(read, o.preprocess); });
    CHECK_THAT(e, Catch::Contains("too short"));
  }
  SECTION("unexciting: the platform at rest") {
    for (size_t i = 1; i < c.cols.size(); ++i)
      for (auto& v : c.cols[i]) v = c.cols[i][0];
    const auto read = fit::SamplesFromColumns(c.source(), joints);
    const auto p = fit::Preprocess(read, o.preprocess);
    const std::string e = ErrorOf([&] { fit::FitDynamics(nominal, {p}, o); });
    CHECK_THAT(e, Catch::Contains("unexciting") && Catch::Contains("do not move"));
  }
  SECTION("unexciting: a vertical motion only (names what it cannot see)") {
    const fit::JointSamples z =
        test::SyntheticLog(reg, theta, 6.0, 0.0005, 1.0, {0, 0, 1, 0, 0, 0});
    const auto p = fit::Preprocess(z, o.preprocess);
    const std::string e = ErrorOf([&] { fit::FitDynamics(nominal, {p}, o); });
    CHECK_THAT(e, Catch::Contains("unexciting") && Catch::Contains("platform.inertia_P_"));
  }
}
