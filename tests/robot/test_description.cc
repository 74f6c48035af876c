// The robot file: the project's copy equals the shared reference, and bad files are rejected with
// an error naming the file and the key path.
#include <catch2/catch.hpp>

#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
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

TEST_CASE("per-joint friction, encoder offsets and the payload are optional and validated",
          "[description]") {
  TempDir dir;
  const std::string good = ReadFile(rapr::test::Rapr9Path());
  std::string key;

  SECTION("today's file: scalar friction everywhere, no offsets, no payload") {
    auto d = LoadRobotDescription(dir.Write("nominal.yaml", good));
    CHECK_FALSE(rapr::robot::HasPerJointFriction(d));
    CHECK_FALSE(d.payload.present);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        auto f = rapr::robot::JointFriction(d, i, k);
        CHECK(f.coulomb_Nm == 0.08);
        CHECK(f.viscous_Nms_per_rad == 0.02);
        CHECK(d.legs[i].joints[k].encoder_zero_offset_rad == 0.0);
      }
  }
  SECTION("an override of one value keeps the scalar default for the other and other joints") {
    std::string t = ReplaceNth(good, "      - name: q22\n",
                               "      - name: q22\n        friction: {coulomb_Nm: 0.11}\n"
                               "        encoder_zero_offset_rad: -0.002\n");
    auto d = LoadRobotDescription(dir.Write("q22.yaml", t));
    CHECK(rapr::robot::HasPerJointFriction(d));
    auto f = rapr::robot::JointFriction(d, 1, 1);
    CHECK(f.coulomb_Nm == 0.11);
    CHECK(f.viscous_Nms_per_rad == 0.02);
    CHECK(d.legs[1].joints[1].encoder_zero_offset_rad == -0.002);
    CHECK(rapr::robot::JointFriction(d, 1, 0).coulomb_Nm == 0.08);
    CHECK(d.legs[1].joints[0].encoder_zero_offset_rad == 0.0);
  }
  SECTION("the shipped as-built file loads with its differences") {
    auto d = LoadRobotDescription(std::string(RAPR_SOURCE_DIR) +
                                  "/scenes/robot/asbuilt/rapr9_asbuilt.yaml");
    REQUIRE(d.payload.present);
    CHECK(d.payload.mass_kg == 0.3);
    CHECK(std::hypot(d.payload.com_B_m.x(), d.payload.com_B_m.y()) == Approx(0.025));
    CHECK(d.actuation.joint_side_inertia_kgm2 ==
          Approx(1.08 * rapr::test::Rapr9().actuation.joint_side_inertia_kgm2).epsilon(1e-9));
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        auto f = rapr::robot::JointFriction(d, i, k);
        CHECK(f.coulomb_Nm >= 0.04);
        CHECK(f.coulomb_Nm <= 0.12);
        CHECK(f.viscous_Nms_per_rad >= 0.01);
        CHECK(f.viscous_Nms_per_rad <= 0.04);
        CHECK(std::abs(d.legs[i].joints[k].encoder_zero_offset_rad) <= 0.003);
      }
  }
  SECTION("negative per-joint Coulomb friction") {
    std::string t = ReplaceNth(good, "      - name: q31\n",
                               "      - name: q31\n        friction: {coulomb_Nm: -0.1}\n");
    std::string msg = LoadError(dir.Write("neg.yaml", t), &key);
    CHECK(key == "legs[2].actuated_joints[0].friction.coulomb_Nm");
    CHECK_THAT(msg, Catch::Contains("neg.yaml:") && Catch::Contains(">= 0"));
  }
  SECTION("unknown key inside a joint's friction") {
    std::string t = ReplaceNth(good, "      - name: q31\n",
                               "      - name: q31\n        friction: {coulomb: 0.1}\n");
    std::string msg = LoadError(dir.Write("unk.yaml", t), &key);
    CHECK(key == "legs[2].actuated_joints[0].friction.coulomb");
    CHECK_THAT(msg, Catch::Contains("unknown key"));
  }
  SECTION("encoder offset outside [-pi, pi] (degrees given as radians)") {
    std::string t = ReplaceNth(good, "      - name: q13\n",
                               "      - name: q13\n        encoder_zero_offset_rad: 5.0\n");
    std::string msg = LoadError(dir.Write("off.yaml", t), &key);
    CHECK(key == "legs[0].actuated_joints[2].encoder_zero_offset_rad");
    // The line of the offending key is named (the joint's entry starts on the line before).
    const size_t at = t.find("encoder_zero_offset_rad: 5.0");
    const int line = 1 + static_cast<int>(std::count(t.begin(), t.begin() + at, '\n'));
    CHECK_THAT(msg, Catch::Contains("off.yaml:" + std::to_string(line) + ":"));
  }
  SECTION("payload: missing COM, zero mass, unphysical inertia") {
    const std::string base =
        "\npayload:\n  mass_kg: 0.3\n  com_body_m: [0.02, 0, 0.03]\n"
        "  inertia_about_com_body_kgm2: [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]\n";
    auto with = [&](const std::string& block) {
      return ReplaceNth(good, "\nlinks:", block + "\nlinks:");
    };
    auto d = LoadRobotDescription(dir.Write("payload.yaml", with(base)));
    CHECK(d.payload.present);
    CHECK(d.payload.com_B_m.isApprox(Eigen::Vector3d(0.02, 0, 0.03)));
    std::string msg = LoadError(
        dir.Write("nocom.yaml", with(ReplaceNth(base, "  com_body_m: [0.02, 0, 0.03]\n", ""))),
        &key);
    CHECK(key == "payload.com_body_m");
    msg =
        LoadError(dir.Write("m0.yaml", with(ReplaceNth(base, "mass_kg: 0.3", "mass_kg: 0"))), &key);
    CHECK(key == "payload.mass_kg");
    msg = LoadError(dir.Write("tri.yaml", with(ReplaceNth(base, "[0, 0, 1e-4]]", "[0, 0, 3e-4]]"))),
                    &key);
    CHECK(key == "payload.inertia_about_com_body_kgm2");
    CHECK_THAT(msg, Catch::Contains("triangle inequality"));
  }
}

TEST_CASE("WriteRobotDescription round-trips the nominal and the as-built files", "[description]") {
  for (const std::string rel :
       {"/scenes/robot/rapr9.yaml", "/scenes/robot/asbuilt/rapr9_asbuilt.yaml"}) {
    INFO(rel);
    const auto d = LoadRobotDescription(std::string(RAPR_SOURCE_DIR) + rel);
    const std::string text =
        rapr::robot::WriteRobotDescription(d, "written by a test\nsecond line");
    CHECK(text.rfind("# written by a test\n# second line\n", 0) == 0);
    const auto e = rapr::robot::ParseRobotDescription(text, "written");
    CHECK(e.platform.mass_kg == d.platform.mass_kg);
    CHECK(e.platform.inertia_about_com_B_kgm2 == d.platform.inertia_about_com_B_kgm2);
    CHECK(e.payload.present == d.payload.present);
    CHECK(e.payload.com_B_m == d.payload.com_B_m);
    CHECK(e.links.rod_inertia_perp_com_kgm2 == d.links.rod_inertia_perp_com_kgm2);
    CHECK(e.actuation.joint_side_inertia_kgm2 == d.actuation.joint_side_inertia_kgm2);
    CHECK(e.home.p_WP_W == d.home.p_WP_W);
    CHECK((e.home.R_WB - d.home.R_WB).norm() < 1e-15);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        const auto &a = d.legs[i].joints[k], &b = e.legs[i].joints[k];
        CHECK(a.name == b.name);
        CHECK(a.pivot_W_m == b.pivot_W_m);
        CHECK(a.crank_at_zero_W_m == b.crank_at_zero_W_m);
        CHECK(a.coulomb_friction_Nm == b.coulomb_friction_Nm);
        CHECK(a.viscous_friction_Nms_per_rad == b.viscous_friction_Nms_per_rad);
        CHECK(a.encoder_zero_offset_rad == b.encoder_zero_offset_rad);
      }
    // Written again: the same bytes, except where the reader normalises (axes, the home quaternion
    // through R): compare those as numbers above; here every other line.
    std::istringstream a(text),
        b(rapr::robot::WriteRobotDescription(e, "written by a test\nsecond line"));
    int differing = 0;
    for (std::string la, lb; std::getline(a, la) && std::getline(b, lb);)
      if (la != lb && la.find("axis_unit_vector") == std::string::npos &&
          la.find("quaternion_wxyz") == std::string::npos &&
          la.find("neutral_axis") == std::string::npos) {
        ++differing;
        INFO(la << "\n" << lb);
        CHECK(la == lb);
      }
    CHECK(differing == 0);
  }
}
