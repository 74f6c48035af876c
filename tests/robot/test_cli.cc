// `rapr model`, `rapr workspace`, `rapr accel` run as the built executable (RAPR_EXE).
#include <catch2/catch.hpp>

#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/common/robot_test_util.h"

using Catch::Matchers::WithinAbs;
using json = nlohmann::json;

namespace {

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

class Sandbox {
 public:
  Sandbox() {
    char tmpl[] = "/tmp/rapr_test_cli_XXXXXX";
    REQUIRE(mkdtemp(tmpl) != nullptr);
    dir_ = tmpl;
  }
  ~Sandbox() { std::system(("rm -rf '" + dir_ + "'").c_str()); }
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream f(dir_ + "/" + name, std::ios::binary);
    f << text;
    return dir_ + "/" + name;
  }
  // Runs `rapr ARGS` with stdin from `stdin_text`.
  RunResult Rapr(const std::string& args, const std::string& stdin_text = "") const {
    std::string in = Write("stdin.txt", stdin_text);
    std::string cmd = std::string("'") + RAPR_EXE + "' " + args + " < '" + in + "' > '" + dir_ +
                      "/out.txt' 2> '" + dir_ + "/err.txt'";
    int st = std::system(cmd.c_str());
    RunResult r;
    REQUIRE(WIFEXITED(st));
    r.exit_code = WEXITSTATUS(st);
    r.out = Slurp(dir_ + "/out.txt");
    r.err = Slurp(dir_ + "/err.txt");
    return r;
  }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

const char* kHomeState =
    R"({"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}})";

}  // namespace

TEST_CASE("rapr model reproduces the README home-pose check values", "[cli]") {
  Sandbox sb;
  RunResult r = sb.Rapr("model", kHomeState);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  json j = json::parse(r.out);
  REQUIRE(j["ok"] == true);
  const double q_ref[3] = {0.712692956, 0.305255738, 0.374129915};
  const double tau_ref[3] = {0.561418816, 0.667311237, 0.649061171};
  const double g_ref[6] = {0, 0, 19.061224808, 0, 0, 0.000589434};
  REQUIRE(j["q"].size() == 9);
  REQUIRE(j["tau"].size() == 9);
  for (int k = 0; k < 9; ++k) {
    CHECK_THAT(j["q"][k].get<double>(), WithinAbs(q_ref[k % 3], 5.01e-10));
    CHECK_THAT(j["tau"][k].get<double>(), WithinAbs(tau_ref[k % 3], 5.01e-10));
  }
  for (int k = 0; k < 6; ++k) CHECK_THAT(j["g"][k].get<double>(), WithinAbs(g_ref[k], 5.01e-10));
  CHECK_THAT(j["cond"]["J"].get<double>(), WithinAbs(23.05, 0.005));
  for (int i = 0; i < 3; ++i)
    CHECK_THAT(j["spherical_joint_angles_deg"][i].get<double>(), WithinAbs(0.0, 1e-4));
  CHECK(j["singularity"]["rank_JlJp"] == 6);
  CHECK(j["in_workspace"] == true);
  // Every output key of the issue is present, matrices as row-major nested arrays.
  for (const char* key : {"q",
                          "s",
                          "J",
                          "Jl",
                          "Kl",
                          "Jp",
                          "Jdot",
                          "M",
                          "C",
                          "g",
                          "u",
                          "zeta",
                          "eta",
                          "Ktilde",
                          "tau",
                          "N_J",
                          "V",
                          "cond",
                          "singularity",
                          "spherical_joint_angles_deg",
                          "in_workspace",
                          "workspace_reason"})
    CHECK(j.contains(key));
  CHECK(j["J"].size() == 9);
  CHECK(j["J"][0].size() == 6);
  CHECK(j["M"].size() == 6);
  CHECK(j["N_J"].size() == 9);
}

TEST_CASE("rapr model: no IK solution, malformed JSON, unknown keys, bad robot file", "[cli]") {
  Sandbox sb;
  SECTION("a pose with no IK solution gives ok false and exit 1") {
    RunResult r = sb.Rapr(
        "model", R"({"pose": {"position_m": [0, 0, 1.5], "quaternion_wxyz": [1, 0, 0, 0]}})");
    CHECK(r.exit_code == 1);
    json j = json::parse(r.out);
    CHECK(j["ok"] == false);
    CHECK(j.contains("error"));
  }
  SECTION("malformed JSON gives line:column and exit 2") {
    // Line 3, the missing comma before the third number (column 29).
    std::string text =
        "{\n  \"pose\": {\"position_m\": [0, 0, 0.52],\n    \"quaternion_wxyz\": [1, 0 0, 0]}}\n";
    std::string file = sb.Write("bad.json", text);
    RunResult r = sb.Rapr("model '" + file + "'");
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    INFO(r.err);
    CHECK_THAT(r.err, Catch::Contains(file + ":3:") && Catch::Contains("malformed JSON"));
    // The column points at the offending token (the 0 after "0 ").
    size_t pos = r.err.find(file + ":3:");
    REQUIRE(pos != std::string::npos);
    int col = std::atoi(r.err.c_str() + pos + file.size() + 3);
    int expected = static_cast<int>(std::string("    \"quaternion_wxyz\": [1, 0 ").size()) + 1;
    CHECK(std::abs(col - expected) <= 1);
  }
  SECTION("malformed JSON on stdin") {
    RunResult r = sb.Rapr("model", "{\"pose\": ");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("<stdin>:1:") && Catch::Contains("malformed JSON"));
  }
  SECTION("a number that overflows a double exits 2, not 3") {
    RunResult r = sb.Rapr(
        "model", R"({"pose": {"position_m": [0, 0, 1e400], "quaternion_wxyz": [1, 0, 0, 0]}})");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("<stdin>") && Catch::Contains("1e400"));
  }
  SECTION("unknown keys exit 2 and name the key") {
    RunResult r = sb.Rapr(
        "model",
        R"({"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}, "twsit": [0,0,0,0,0,0]})");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("twsit") && Catch::Contains("unknown key"));
    RunResult r2 = sb.Rapr(
        "model",
        R"({"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}, "target": {"acel": [0,0,0,0,0,0]}})");
    CHECK(r2.exit_code == 2);
    CHECK_THAT(r2.err, Catch::Contains("target.acel"));
  }
  SECTION("a bad robot file exits 2 naming the file and the key") {
    std::string yaml = Slurp(rapr::test::Rapr9Path());
    size_t pos = yaml.find("  mass_kg: 0.6   #");
    REQUIRE(pos != std::string::npos);
    yaml.replace(pos, 18, "  mass_kg: -0.6   #");
    std::string robot = sb.Write("bad_robot.yaml", yaml);
    for (const char* cmd : {"model", "workspace", "accel"}) {
      INFO("rapr " << cmd);
      RunResult r = sb.Rapr(std::string(cmd) + " --robot '" + robot + "'", kHomeState);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.err, Catch::Contains(robot) && Catch::Contains("platform.mass_kg"));
    }
  }
}

TEST_CASE("rapr workspace: 90 deg tilt in every direction and +-75 deg torsion", "[cli]") {
  Sandbox sb;
  RunResult r = sb.Rapr("workspace --json -");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  json j = json::parse(r.out);
  CHECK(j["min_max_tilt_deg"].get<double>() >= 90.0);
  REQUIRE(j["per_azimuth"].size() >= 24);
  for (const auto& a : j["per_azimuth"]) CHECK(a["max_tilt_deg"].get<double>() >= 90.0);
  CHECK(j["torsion_range_deg"][0].get<double>() <= -75.0);
  CHECK(j["torsion_range_deg"][1].get<double>() >= 75.0);
}

TEST_CASE("rapr accel: 2 g and 200 rad/s^2 in the worst direction at home", "[cli]") {
  Sandbox sb;
  RunResult r = sb.Rapr("accel");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  json j = json::parse(r.out);
  CHECK(j["holds_gravity"] == true);
  CHECK(j["worst_linear_mps2"].get<double>() >= 2 * 9.81);
  CHECK(j["worst_angular_rad_per_s2"].get<double>() >= 200.0);
}
