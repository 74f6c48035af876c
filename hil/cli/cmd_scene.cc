// `rapr scene`: generate the MuJoCo scene (scenes/rapr9.xml) from the robot file, or check that the
// committed scene is up to date (--check).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "hil/cli/command_registry.h"
#include "hil/cli/robot_analysis.h"
#include "plugin/scene/mjcf_io.h"
#include "plugin/scene/scene_generator.h"

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;

// Index (1-based) of the first line where a and b differ.
int FirstDifferentLine(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    bool ga = static_cast<bool>(std::getline(sa, la)), gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) return 0;
    if (ga != gb || la != lb) return line;
  }
}

CommandRegistrar reg_scene(30, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand("scene", "Generate the MuJoCo scene (MJCF) from the robot file");
  auto robot = std::make_shared<std::string>(DefaultRobotPath());
  auto out = std::make_shared<std::string>((fs::path(SourceDir()) / "scenes/rapr9.xml").string());
  auto check = std::make_shared<bool>(false);
  auto timestep = std::make_shared<double>(scene::SceneOptions{}.timestep_s);
  sub->add_option("--robot", *robot, "Robot file (rapr9.yaml format)");
  sub->add_option("--out", *out, "MJCF file to write (or to compare with --check)");
  sub->add_option("--timestep", *timestep, "MuJoCo timestep, s")->check(CLI::PositiveNumber)
      ->check(kFiniteNumber);
  auto platform = std::make_shared<std::string>("ball");
  auto tolerance = std::make_shared<double>(scene::SceneOptions{}.solver_tolerance);
  sub->add_option("--platform", *platform,
                  "How the platform is carried: ball (ball joint at S_1 on leg 1's distal link, "
                  "nv 30, 8 connects; the committed scene) or free (freejoint + 3 connects, nv 33, "
                  "9 connects: the formulation before issue 13)")
      ->check(CLI::IsMember({"ball", "free"}))
      ->capture_default_str();
  sub->add_option("--tolerance", *tolerance, "Newton solver tolerance")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  auto legacy = std::make_shared<bool>(false);
  sub->add_flag("--legacy", *legacy,
                "The formulation before issue 13 (freejoint platform + 3 connects, solimp 0.99 "
                "0.999, collision detection on); --platform and --tolerance are then ignored");
  auto ft_sensors = std::make_shared<bool>(false);
  sub->add_flag("--ft-sensors", *ft_sensors,
                "Keep MuJoCo's handle_force / handle_torque sensors (every step then runs "
                "mj_rnePostConstraint over all bodies; --legacy has them)");
  sub->add_flag("--check", *check, "Compare with the existing file instead of writing; exit 1 if it differs");
  sub->callback([=]() {
    robot::RobotDescription desc = LoadRobotOrExit(*robot);
    scene::SceneOptions opt;
    if (*legacy) {
      opt = scene::BeforeIssue13Options();
    } else {
      opt.platform_mount = *platform == "free" ? scene::PlatformMount::kFreeJoint
                                               : scene::PlatformMount::kBallOnLeg1Distal;
      opt.solver_tolerance = *tolerance;
      opt.handle_ft_sensors = *ft_sensors;
    }
    opt.timestep_s = *timestep;
    // The robot file as seen from the MJCF's directory (custom text rapr_robot_file).
    fs::path out_dir = fs::weakly_canonical(fs::absolute(*out)).parent_path();
    fs::path robot_abs = fs::weakly_canonical(fs::absolute(*robot));
    fs::path rel = robot_abs.lexically_relative(out_dir);
    // Relative when the robot file lies below the MJCF's directory (the committed scene), else absolute.
    const bool below = !rel.empty() && rel.begin()->string() != "..";
    opt.robot_file_relative = below ? rel.generic_string() : robot_abs.generic_string();
    std::string xml;
    try {
      xml = scene::GenerateMjcf(desc, opt);
    } catch (const scene::SceneError& e) {
      throw Exit{kExitBadInput, std::string(e.what())};
    }
    // Refuse to write a scene MuJoCo cannot compile.
    std::string err;
    mjModel* m = scene::LoadMjcfString(xml, "generated scene", &err);
    if (!m) throw Exit{kExitInternal, "MuJoCo rejects the generated scene: " + err};
    mj_deleteModel(m);
    if (*check) {
      std::ifstream f(*out, std::ios::binary);
      if (!f) {
        std::cerr << "rapr scene: " << *out << " does not exist; run `rapr scene --out " << *out << "`\n";
        *exit_code = kExitFailed;
        return;
      }
      std::stringstream ss;
      ss << f.rdbuf();
      const std::string committed = ss.str();
      if (committed == xml) {
        std::cout << *out << " is up to date with " << *robot << "\n";
        *exit_code = kExitOk;
      } else {
        std::cerr << "rapr scene: " << *out << " differs from the generator's output (first at line "
                  << FirstDifferentLine(committed, xml) << "); regenerate with `rapr scene --robot "
                  << *robot << " --out " << *out << "`\n";
        *exit_code = kExitFailed;
      }
      return;
    }
    std::ofstream f(*out, std::ios::binary | std::ios::trunc);
    if (!f) throw Exit{kExitInternal, *out + ": cannot write"};
    f << xml;
    f.close();
    if (!f) throw Exit{kExitInternal, *out + ": write failed"};
    std::cout << "wrote " << *out << " (" << xml.size() << " bytes) from " << *robot << "\n";
    *exit_code = kExitOk;
  });
});

}  // namespace
}  // namespace rapr::cli
