// The robot file: the project's copy equals the shared reference, and bad files are rejected with
// an error naming the file and the key path.
#include <catch2/catch.hpp>

#include <stdlib.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "plugin/robot/robot_description.h"
#include "tests/common/robot_test_util.h"

using rapr::robot::LoadRobotDescription;
using rapr::robot::RobotFileError;

namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  REQUIRE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A temporary directory removed at the end of the test case.
struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/rapr_test_robot_XXXXXX";
    REQUIRE(mkdtemp(tmpl) != nullptr);
    path = tmpl;
  }
  ~TempDir() { std::system(("rm -rf '" + path + "'").c_str()); }
  std::string Write(const std::string& name, const std::string& text) const {
    std::string p = path + "/" + name;
    std::ofstream f(p, std::ios::binary);
    f << text;
    return p;
  }
};

// Replaces the n-th (0-based) occurrence of `from` in `text`; fails the test when it is absent.
std::string ReplaceNth(std::string text, const std::string& from, const std::string& to,
                       int n = 0) {
  size_t pos = text.find(from);
  for (int k = 0; k < n && pos != std::string::npos; ++k) pos = text.find(from, pos + 1);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  return text;
}

// Loads `path` and returns the error message; fails when the file loads.
std::string LoadError(const std::string& path, std::string* key = nullptr) {
  try {
    LoadRobotDescription(path);
  } catch (const RobotFileError& e) {
    if (key) *key = e.key();
    return e.what();
  }
  FAIL("the robot file " << path << " was accepted");
  return {};
}

}  // namespace

TEST_CASE("scenes/robot/rapr9.yaml equals ../shared/robot/rapr9.yaml byte for byte", "[shared]") {
  const std::string shared = std::string(RAPR_SHARED_DIR) + "/robot/rapr9.yaml";
  const std::string ours = rapr::test::Rapr9Path();
  const std::string a = ReadFile(ours), b = ReadFile(shared);
  REQUIRE(!a.empty());
  REQUIRE(a.size() == b.size());
  REQUIRE(a == b);
}

TEST_CASE("the unmodified robot file loads with the values of the file", "[description]") {
  TempDir dir;
  const std::string text = ReadFile(rapr::test::Rapr9Path());
  const std::string path = dir.Write("rapr9.yaml", text);
  auto d = LoadRobotDescription(path);
  CHECK(d.source_file == path);
  CHECK(d.platform.mass_kg == 0.6);
  CHECK(d.legs[2].joints[2].axis_W.isApprox(Eigen::Vector3d(0.173648177667, 0.984807753012, 0),
                                            1e-9));
  CHECK(d.legs[1].distal_link_length_m == 0.42);
  CHECK(d.actuation.joint_side_inertia_kgm2 == 0.023170588235);
  CHECK(d.gains.K_translational_N_per_m == 600.0);
  CHECK(d.home.p_WP_W.isApprox(Eigen::Vector3d(0, 0, 0.52)));
}

TEST_CASE("bad robot files give an error naming the file and the key path", "[description]") {
  TempDir dir;
  const std::string good = ReadFile(rapr::test::Rapr9Path());
  std::string key;

  SECTION("missing key") {
    std::string p =
        dir.Write("missing.yaml", ReplaceNth(good, "  mass_kg: 0.6   #", "  #mass_kg: 0.6   #"));
    std::string msg = LoadError(p, &key);
    CHECK(key == "platform.mass_kg");
    CHECK_THAT(msg, Catch::Contains(p) && Catch::Contains("platform.mass_kg") &&
                        Catch::Contains("missing"));
  }
  SECTION("wrong length") {
    std::string p = dir.Write("length.yaml", ReplaceNth(good, "pivot_position_m: [0.24, 0.0, 0.1]",
                                                        "pivot_position_m: [0.24, 0.0]"));
    std::string msg = LoadError(p, &key);
    CHECK(key == "legs[0].actuated_joints[0].pivot_position_m");
    CHECK_THAT(msg, Catch::Contains(p) &&
                        Catch::Contains("legs[0].actuated_joints[0].pivot_position_m") &&
                        Catch::Contains("3"));
  }
  SECTION("non-unit axis") {
    std::string p = dir.Write(
        "axis.yaml",
        ReplaceNth(good, "axis_unit_vector_unitless: [-0.173648177667, 0.984807753012, 0.0]",
                   "axis_unit_vector_unitless: [-0.2, 0.984807753012, 0.0]"));
    std::string msg = LoadError(p, &key);
    CHECK(key == "legs[1].actuated_joints[1].axis_unit_vector_unitless");
    CHECK_THAT(msg, Catch::Contains(p) &&
                        Catch::Contains("legs[1].actuated_joints[1].axis_unit_vector_unitless") &&
                        Catch::Contains("unit"));
  }
  SECTION("non-positive length") {
    // The third leg's distal link (4-space indent: inside `legs`, not `design`).
    std::string p = dir.Write("len.yaml", ReplaceNth(good, "\n    distal_link_length_m: 0.42",
                                                     "\n    distal_link_length_m: 0.0", 2));
    std::string msg = LoadError(p, &key);
    CHECK(key == "legs[2].distal_link_length_m");
    CHECK_THAT(msg, Catch::Contains(p) && Catch::Contains("legs[2].distal_link_length_m") &&
                        Catch::Contains("> 0"));
  }
  SECTION("non-positive mass") {
    std::string p = dir.Write("mass.yaml", ReplaceNth(good, "distal_link_mass_kg: 0.25   #",
                                                      "distal_link_mass_kg: -0.25   #"));
    std::string msg = LoadError(p, &key);
    CHECK(key == "links.distal_link_mass_kg");
    CHECK_THAT(msg, Catch::Contains(p) && Catch::Contains("links.distal_link_mass_kg"));
  }
  SECTION("non-positive mass in a list") {
    std::string p = dir.Write(
        "crank_mass.yaml",
        ReplaceNth(good, "crank_mass_kg: [0.2, 0.15, 0.15]", "crank_mass_kg: [0.2, 0.0, 0.15]"));
    std::string msg = LoadError(p, &key);
    CHECK(key == "links.crank_mass_kg[1]");
    CHECK_THAT(msg, Catch::Contains(p) && Catch::Contains("links.crank_mass_kg[1]"));
  }
  SECTION("malformed YAML") {
    std::string p =
        dir.Write("malformed.yaml", ReplaceNth(good, "  mass_kg: 0.6   #", "  mass_kg: [0.6   #"));
    std::string msg = LoadError(p, &key);
    CHECK_THAT(msg, Catch::Contains(p) && Catch::Contains("malformed YAML"));
  }
  SECTION("unknown key") {
    std::string p = dir.Write(
        "unknown.yaml",
        ReplaceNth(good, "  mass_kg: 0.6   #", "  mass_kilograms: 0.6\n  mass_kg: 0.6   #"));
    std::string msg = LoadError(p, &key);
    CHECK(key == "platform.mass_kilograms");
    CHECK_THAT(msg, Catch::Contains(p) && Catch::Contains("platform.mass_kilograms") &&
                        Catch::Contains("unknown key"));
  }
  SECTION("missing file") {
    std::string p = dir.path + "/does_not_exist.yaml";
    std::string msg = LoadError(p, &key);
    CHECK_THAT(msg, Catch::Contains(p));
  }
}
