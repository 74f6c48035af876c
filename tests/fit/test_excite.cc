// The Fourier excitation segment (hil/sim FourierSpec, written by `rapr excite`): the shipped
// scenarios load, the target is at rest at both ends, and its twist and acceleration are the
// derivatives of its pose; a coefficient set that is not at rest is refused with its key and line.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "hil/sim/scenario.h"
#include "hil/sim/trajectory.h"

using namespace rapr;

namespace {
robot::Vector6d PoseDiff(const robot::Pose& a,
                         const robot::Pose& b) {  // b - a as [dp; rotation vector]
  robot::Vector6d d;
  d.head<3>() = b.p_WP_W - a.p_WP_W;
  Eigen::AngleAxisd aa(b.R_WB * a.R_WB.transpose());
  d.tail<3>() = aa.angle() * aa.axis();
  return d;
}
}  // namespace

TEST_CASE(
    "the shipped excitation scenarios: Fourier targets at rest at the ends, consistent derivatives",
    "[excite]") {
  for (const char* name : {"excite", "excite_validate"}) {
    INFO(name);
    const sim::Scenario sc = sim::LoadScenario(
        std::string(RAPR_SOURCE_DIR) + "/scenes/scenarios/" + name + ".yaml", RAPR_SOURCE_DIR);
    const sim::Phase* ex = nullptr;
    for (const auto& p : sc.phases)
      if (p.name == "excite") ex = &p;
    REQUIRE(ex);
    REQUIRE(ex->trajectory.size() == 1);
    const sim::Segment& s = ex->trajectory[0];
    REQUIRE(s.kind == sim::Segment::Kind::kFourier);
    const robot::Pose start;
    control::Target a, b, c;
    for (double t : {0.0, s.duration_s}) {
      sim::SampleFourier(s.fourier, start, t, &a);
      CHECK(a.twist.norm() < 1e-9);
      CHECK(a.accel.norm() < 1e-8);
      CHECK(PoseDiff(start, a.pose).norm() < 1e-9);
    }
    double moved = 0;
    const double h = 1e-5;
    for (int k = 1; k < 40; ++k) {
      const double t = k * s.duration_s / 40;
      sim::SampleFourier(s.fourier, start, t - h, &a);
      sim::SampleFourier(s.fourier, start, t, &b);
      sim::SampleFourier(s.fourier, start, t + h, &c);
      const robot::Vector6d v = (PoseDiff(b.pose, c.pose) - PoseDiff(b.pose, a.pose)) / (2 * h);
      CHECK((v - b.twist).norm() < 1e-6 * (1 + b.twist.norm()));
      const robot::Vector6d acc = (c.twist - a.twist) / (2 * h);
      CHECK((acc - b.accel).norm() < 1e-5 * (1 + b.accel.norm()));
      moved = std::max(moved, b.twist.norm());
    }
    CHECK(moved > 0.05);
  }
}

TEST_CASE("a Fourier segment not at rest at its ends is refused with its key", "[excite]") {
  const std::string path = std::string(RAPR_SOURCE_DIR) + "/scenes/scenarios/excite.yaml";
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  const size_t at = text.find("            - [", text.find("sin:"));
  REQUIRE(at != std::string::npos);
  text.insert(at + 15, "0.01 + ");  // not a number: the parser refuses it ...
  const std::string tmp = "/tmp/rapr_test_excite_bad.yaml";
  std::ofstream(tmp) << text;
  CHECK_THROWS_AS(sim::LoadScenario(tmp, RAPR_SOURCE_DIR), sim::ScenarioError);
  // ... and a number that breaks the rest condition.
  text = ss.str();
  const size_t comma = text.find(',', at);
  text.replace(at + 15, comma - at - 15, "0.123");  // x's first sine coefficient: sum l sin[l] != 0
  std::ofstream(tmp) << text;
  try {
    sim::LoadScenario(tmp, RAPR_SOURCE_DIR);
    FAIL("accepted");
  } catch (const sim::ScenarioError& e) {
    CHECK_THAT(e.what(), Catch::Contains("fourier.sin") && Catch::Contains("at rest"));
  }
  std::remove(tmp.c_str());
}
