// `rapr fit dynamics` end to end: a synthetic run directory (log.csv at full precision, log.json
// naming the plant's robot file) fitted by the executable; fit.json's errors against the truth;
// the fitted robot file loads; a bad run gives exit 2 and names the column.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hil/fit/dynamics_fit.h"
#include "tests/common/robot_test_util.h"
#include "tests/fit/synthetic.h"

using namespace rapr;
namespace fs = std::filesystem;

namespace {
const std::string kAsBuilt =
    std::string(RAPR_SOURCE_DIR) + "/scenes/robot/asbuilt/rapr9_asbuilt.yaml";

void WriteRun(const fs::path& dir, const fit::JointSamples& s, const std::array<std::string, 9>& j,
              const std::string& plant) {
  fs::create_directories(dir);
  std::ofstream f(dir / "log.csv");
  f << "time_s,tick";
  for (const auto& n : j) f << ",q_meas_" << n << "_rad";
  for (const auto& n : j) f << ",tau_applied_" << n << "_Nm";
  f << "\n";
  char buf[40];
  for (size_t r = 0; r < s.time_s.size(); ++r) {
    std::snprintf(buf, sizeof buf, "%.17g", s.time_s[r]);
    f << buf << "," << r;
    for (int k = 0; k < 9; ++k) std::snprintf(buf, sizeof buf, ",%.17g", s.q_rad[r][k]), f << buf;
    for (int k = 0; k < 9; ++k) std::snprintf(buf, sizeof buf, ",%.17g", s.tau_Nm[r][k]), f << buf;
    f << "\n";
  }
  std::ofstream(dir / "log.json") << nlohmann::json{
      {"robot_file", plant},
      {"period_us", 500}}.dump();
}

int Run(const std::string& args, std::string* out) {
  const std::string cmd = std::string(RAPR_EXE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  char buf[4096];
  out->clear();
  while (fgets(buf, sizeof buf, p)) *out += buf;
  const int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST_CASE("rapr fit dynamics fits a synthetic as-built run back and writes a loadable file",
          "[cli]") {
  const auto& nominal = test::Rapr9();
  const auto joints = robot::JointNames(nominal);
  fit::DynamicsRegressor reg(nominal, 0.02);
  const Eigen::VectorXd truth = fit::DynamicsParametersOf(robot::LoadRobotDescription(kAsBuilt));
  const fs::path dir = fs::temp_directory_path() / "rapr_test_fit_cli";
  fs::remove_all(dir);
  WriteRun(dir / "run", test::SyntheticLog(reg, truth, 14.0, 0.0005, 1.6), joints, kAsBuilt);
  WriteRun(dir / "val", test::SyntheticLog(reg, truth, 6.0, 0.0005, 1.3), joints, kAsBuilt);
  std::string out;
  const int rc = Run("fit dynamics " + (dir / "run").string() + " --validate " +
                         (dir / "val").string() + " --out " + (dir / "fit/fitted.yaml").string() +
                         " --cutoff 60 --tau-cutoff 0 --smooth-sign 0.02",
                     &out);
  INFO(out);
  REQUIRE(rc == 0);
  std::ifstream jf(dir / "fit/fit.json");
  REQUIRE(jf.good());
  nlohmann::json j;
  jf >> j;
  CHECK(j["truth_robot_file"] == kAsBuilt);
  CHECK(j["ceres"]["usable"] == true);
  CHECK(j["identifiability"]["rank"] == 46);
  CHECK(j["torque_rms_Nm"]["fit_data"].get<double>() < 1e-5);
  CHECK(j["torque_rms_Nm"]["validation"].get<double>() < 1e-5);
  CHECK(j["torque_rms_Nm"]["validation_nominal"].get<double>() > 0.01);
  int checked = 0;
  for (const auto& p : j["parameters"]) {
    if (!p["identifiable"].get<bool>() || std::abs(p["truth"].get<double>()) < 1e-3) continue;
    INFO(p.dump());
    CHECK(std::abs(p["error_percent"].get<double>()) < 1e-4);
    ++checked;
  }
  CHECK(checked > 30);
  // The fitted file loads, carries a payload, and is dynamically equivalent to the truth: the held
  // parameters stay nominal and the fitted combinations absorb them, so Y theta is the truth's.
  const auto fitted = robot::LoadRobotDescription((dir / "fit/fitted.yaml").string());
  REQUIRE(fitted.payload.present);
  const Eigen::VectorXd th_file = fit::DynamicsParametersOf(fitted);
  for (int n = 0; n < 20; ++n) {
    const test::Motion m = test::MotionAt(nominal.home, 0.53 * n, 1.4);
    fit::RegressorRow Y;
    robot::Vector9d q, qd, qdd;
    REQUIRE(reg.EvaluateAtPose(m.pose, m.twist, m.twist_rate, &Y, &q, &qd, &qdd));
    CHECK((Y * th_file - Y * truth).norm() < 1e-6 * (Y * truth).norm());
  }
  std::ifstream md(dir / "fit/fit.md");
  std::stringstream ms;
  ms << md.rdbuf();
  CHECK_THAT(ms.str(), Catch::Contains("| platform.mass_kg | 0.6 |") &&
                           Catch::Contains("- links.distal.m2_kgm2: in platform.mass_kg"));
  // A run without the applied torques: exit 2, the column named.
  fs::create_directories(dir / "bad");
  std::ofstream(dir / "bad/log.csv") << "time_s,q_meas_q11_rad\n0,0\n";
  CHECK(Run("fit dynamics " + (dir / "bad").string() + " --out " + (dir / "badfit/f.yaml").string(),
            &out) == 2);
  CHECK_THAT(out, Catch::Contains("q_meas_q12_rad") || Catch::Contains("tau_applied_q11_Nm"));
  fs::remove_all(dir);
}

// The MuJoCo as-built plant: excitation and held-out validation runs, the fit from their measured
// columns, the truth from the sidecar's plant_robot_file. Slow (two runs): label `fit;scenario`.
TEST_CASE(
    "MuJoCo as-built plant: the fit explains the held-out run far better than the nominal model",
    "[.][mujoco]") {
  const fs::path dir = fs::temp_directory_path() / "rapr_test_fit_mujoco";
  fs::remove_all(dir);
  const std::string sc = std::string(RAPR_SOURCE_DIR) + "/scenes/scenarios/";
  std::string out;
  REQUIRE(Run("run " + sc + "excite_asbuilt.yaml --quiet --out " + (dir / "excite").string(),
              &out) == 0);
  REQUIRE(Run("run " + sc + "excite_validate_asbuilt.yaml --quiet --out " + (dir / "val").string(),
              &out) == 0);
  REQUIRE(Run("fit dynamics " + (dir / "excite").string() + " --validate " +
                  (dir / "val").string() + " --out " + (dir / "fit/fitted.yaml").string(),
              &out) == 0);
  INFO(out);
  std::ifstream jf(dir / "fit/fit.json");
  nlohmann::json j;
  jf >> j;
  CHECK(j["truth_robot_file"].get<std::string>().find("rapr9_asbuilt.yaml") != std::string::npos);
  CHECK(j["identifiability"]["rank"] == 46);
  const double val = j["torque_rms_Nm"]["validation"],
               val_nom = j["torque_rms_Nm"]["validation_nominal"];
  std::printf("[fit] MuJoCo as-built: validation torque RMS %.4g N m fitted, %.4g N m nominal\n",
              val, val_nom);
  CHECK(val < 0.25 * val_nom);
  for (const auto& p : j["parameters"])
    if (p["name"] == "platform.mass_kg") {
      std::printf("[fit] MuJoCo as-built: platform + payload mass error %.3g %%\n",
                  p["error_percent"].get<double>());
      CHECK(std::abs(p["error_percent"].get<double>()) <
            5.0);  // 2.5 % measured (README: the 2 % target is not met)
    }
  CHECK(robot::LoadRobotDescription((dir / "fit/fitted.yaml").string()).payload.present);
  // Kinematic calibration of the same runs: the tracker's poses (truth + seeded noise).
  REQUIRE(Run("fit kinematics " + (dir / "excite").string() + " --validate " +
                  (dir / "val").string() + " --out " + (dir / "kin/cal.yaml").string(),
              &out) == 0);
  INFO(out);
  std::ifstream kf(dir / "kin/kinematics_fit.json");
  nlohmann::json k;
  kf >> k;
  const double before = k["pose_error"]["validation_before"]["position_rms_m"],
               after = k["pose_error"]["validation_after"]["position_rms_m"];
  std::printf(
      "[fit] MuJoCo as-built kinematics: held-out pose error RMS %.1f um -> %.1f um, "
      "reduced chi^2 %.3g\n",
      before * 1e6, after * 1e6, k["reduced_chi2"].get<double>());
  CHECK(k["rank"] == 18);
  CHECK(before > 500e-6);
  CHECK(after < 50e-6);  // the tracker's noise: 35 um RMS in 3D (1.0 mm uncalibrated)
  CHECK(k["reduced_chi2"].get<double>() < 1.5);
  for (const auto& p : k["parameters"]) {
    INFO(p.dump());
    CHECK(std::abs(p["fitted"].get<double>() - p["truth"].get<double>()) <
          5 * p["sigma"].get<double>());
  }
  const auto cal = robot::LoadRobotDescription((dir / "kin/cal.yaml").string());
  CHECK(cal.legs[2].joints[0].encoder_zero_offset_rad == Approx(0.0029).margin(1e-4));
  // A log without the tracker's pose columns: exit 2, the column named.
  fs::create_directories(dir / "nopose");
  std::ofstream(dir / "nopose/log.csv") << "time_s,q_meas_q11_rad\n0,0\n";
  CHECK(Run("fit kinematics " + (dir / "nopose").string() + " --out " +
                (dir / "kin2/c.yaml").string(),
            &out) == 2);
  CHECK_THAT(out, Catch::Contains("q_meas_q12_rad") || Catch::Contains("p_true"));
  fs::remove_all(dir);
}
