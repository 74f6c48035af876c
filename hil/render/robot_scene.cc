#include "hil/render/robot_scene.h"

#include <filesystem>

#include "plugin/scene/mjcf_io.h"

namespace rapr::render {

RobotScene::RobotScene(const std::string& scene_file, const std::string& robot_file, int width,
                       int height, int samples)
    : scene_file_(scene_file) {
  namespace fs = std::filesystem;
  std::string err;
  m_ = scene::LoadMjcfFile(scene_file, &err);
  if (!m_) throw RenderError(err);
  robot_file_ = robot_file;
  if (robot_file_.empty()) {
    int id = mj_name2id(m_, mjOBJ_TEXT, "rapr_robot_file");
    if (id < 0) {
      mj_deleteModel(m_);
      throw RenderError(scene_file + ": no custom text rapr_robot_file; give --robot FILE");
    }
    std::string rel = m_->text_data + m_->text_adr[id];
    fs::path p(rel);
    robot_file_ = p.is_absolute() ? rel : (fs::path(scene_file).parent_path() / p).string();
  }
  try {
    desc_ = robot::LoadRobotDescription(robot_file_);
    kin_ = std::make_unique<robot::RobotKinematics>(desc_);
    placer_ = std::make_unique<RobotPlacer>(m_, *kin_);
    renderer_ = std::make_unique<Renderer>(m_, width, height, samples);
  } catch (const robot::RobotFileError& e) {
    mj_deleteModel(m_);
    throw RenderError(e.what());
  } catch (...) {
    mj_deleteModel(m_);
    throw;
  }
  d_ = mj_makeData(m_);
  Reset();
}

RobotScene::~RobotScene() {
  renderer_.reset();
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

void RobotScene::Reset() {
  mj_resetData(m_, d_);
  mj_forward(m_, d_);
}

void RobotScene::PlaceAt(const robot::Pose& pose) {
  Reset();
  robot::Vector9d q;
  robot::IkStatus s = kin_->InverseKinematics(pose, &q);
  if (s != robot::IkStatus::kOk)
    throw RenderError(std::string("the pose has no inverse-kinematics solution (") +
                      robot::ToString(s) + ")");
  placer_->Place(d_, pose, q);
}

CameraSpec OverviewFreeCamera() {
  return CameraSpec::Free(Eigen::Vector3d(0, 0, 0.38), 1.25, -60, -22);
}

}  // namespace rapr::render
