#include "hil/render/offscreen.h"

#include <dlfcn.h>

#include <GL/osmesa.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace rapr::render {
namespace {

// OSMesa is loaded at run time (dlopen), not linked: `rapr` runs everywhere, and a machine without
// it gets a message naming the package instead of a loader error. $RAPR_OSMESA_LIBRARY overrides
// the library (tests use a missing one to check that message).
using CreateContextExtFn = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
using MakeCurrentFn = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
using GetStringFn = const GLubyte* (*)(GLenum);

struct GlState {
  bool ok = false;
  std::string error;
  void* lib = nullptr;
  OSMesaContext ctx = nullptr;
  std::vector<uint8_t> buffer;
  GetStringFn get_string = nullptr;
};

GlState& Gl() {
  static GlState s;
  return s;
}

void InitGl() {
  GlState& s = Gl();
  const char* override_lib = std::getenv("RAPR_OSMESA_LIBRARY");
  std::vector<std::string> names;
  if (override_lib && *override_lib)
    names = {override_lib};
  else
    names = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
  std::string tried;
  for (const auto& n : names) {
    s.lib = dlopen(n.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (s.lib) break;
    tried += (tried.empty() ? "" : ", ") + n;
  }
  if (!s.lib) {
    s.error = "OSMesa not found (tried " + tried +
              "): install Debian's libosmesa6 (apt-get install libosmesa6, or scripts/setup.sh)";
    return;
  }
  auto create = reinterpret_cast<CreateContextExtFn>(dlsym(s.lib, "OSMesaCreateContextExt"));
  auto make_current = reinterpret_cast<MakeCurrentFn>(dlsym(s.lib, "OSMesaMakeCurrent"));
  auto get_proc =
      reinterpret_cast<OSMESAproc (*)(const char*)>(dlsym(s.lib, "OSMesaGetProcAddress"));
  if (!create || !make_current || !get_proc) {
    s.error =
        "the OSMesa library has no OSMesaCreateContextExt/OSMesaMakeCurrent: install "
        "Debian's libosmesa6";
    return;
  }
  s.get_string = reinterpret_cast<GetStringFn>(get_proc("glGetString"));
  s.ctx = create(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!s.ctx) {
    s.error = "OSMesaCreateContextExt failed (software rendering unavailable)";
    return;
  }
  // The window-system buffer is not drawn into (MuJoCo's offscreen framebuffer is); keep it small.
  const int kW = 64, kH = 64;
  s.buffer.assign(size_t(4) * kW * kH, 0);
  if (!make_current(s.ctx, s.buffer.data(), GL_UNSIGNED_BYTE, kW, kH)) {
    s.error = "OSMesaMakeCurrent failed";
    return;
  }
  s.ok = true;
}

// MuJoCo's default mju_error waits for Enter on stdin ("Press Enter to exit"): headless, that is a
// hang. Print the message and exit with the internal-error code instead.
void MjErrorExit(const char* msg) {
  std::fprintf(stderr, "rapr: MuJoCo error: %s\n", msg ? msg : "?");
  std::fflush(stderr);
  std::_Exit(3);
}

}  // namespace

void EnsureGlContext() {
  static std::once_flag once;
  std::call_once(once, InitGl);
  if (!Gl().ok) throw RenderError(Gl().error);
}

std::string Renderer::GlRendererString() {
  EnsureGlContext();
  auto str = [](GLenum e) {
    const GLubyte* s = Gl().get_string ? Gl().get_string(e) : nullptr;
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return str(GL_RENDERER) + " | " + str(GL_VERSION);
}

Renderer::Renderer(mjModel* m, int width, int height, int samples)
    : m_(m), width_(width), height_(height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw RenderError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                      " outside 16..8192");
  EnsureGlContext();
  if (!mju_user_error) mju_user_error = MjErrorExit;
  m_->vis.global.offwidth = width;
  m_->vis.global.offheight = height;
  m_->vis.quality.offsamples = samples;
  mjv_defaultScene(&scn_);
  mjv_defaultCamera(&cam_);
  mjv_defaultOption(&opt_);
  mjv_defaultPerturb(&pert_);
  mjr_defaultContext(&con_);
  mjv_makeScene(m_, &scn_, 6000);
  // The GL context is known good here; should MuJoCo still fail, mju_error prints its message and
  // exits (MuJoCo's own handling), it does not crash.
  mjr_makeContext(m_, &con_, mjFONTSCALE_150);
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  if (con_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
    throw RenderError("MuJoCo's offscreen framebuffer is not supported by this OpenGL context");
  }
  if (con_.offWidth != width || con_.offHeight != height) {
    std::string got = std::to_string(con_.offWidth) + "x" + std::to_string(con_.offHeight);
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
    throw RenderError("offscreen buffer is " + got + ", not the requested size");
  }
  buf_.resize(size_t(3) * width * height);
}

Renderer::~Renderer() {
  mjr_freeContext(&con_);
  mjv_freeScene(&scn_);
}

void Renderer::SetCamera(const mjData* d, const CameraSpec& cam) {
  mjv_defaultCamera(&cam_);
  if (!cam.scene_camera.empty()) {
    int id = mj_name2id(m_, mjOBJ_CAMERA, cam.scene_camera.c_str());
    if (id < 0) throw RenderError("the scene has no camera '" + cam.scene_camera + "'");
    cam_.type = mjCAMERA_FIXED;
    cam_.fixedcamid = id;
  } else {
    cam_.type = mjCAMERA_FREE;
    for (int i = 0; i < 3; ++i) cam_.lookat[i] = cam.lookat_W_m[i];
    cam_.distance = cam.distance_m;
    cam_.azimuth = cam.azimuth_deg;
    cam_.elevation = cam.elevation_deg;
  }
}

void Renderer::Draw(const mjData* d, const CameraSpec& cam, const std::vector<mjvGeom>& extra,
                    const std::vector<Label>& labels) {
  SetCamera(d, cam);
  mjv_updateScene(m_, const_cast<mjData*>(d), &opt_, &pert_, &cam_, mjCAT_ALL, &scn_);
  if (scn_.ngeom + static_cast<int>(extra.size()) > scn_.maxgeom)
    throw RenderError("too many markers: " + std::to_string(extra.size()) + " (room for " +
                      std::to_string(scn_.maxgeom - scn_.ngeom) + ")");
  for (const auto& g : extra) scn_.geoms[scn_.ngeom++] = g;
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scn_, &con_);
  for (const auto& l : labels) {
    if (l.overlay)
      mjr_overlay(mjFONT_NORMAL, l.gridpos, viewport, l.text.c_str(), nullptr, &con_);
    else {
      // mjr_label draws the box (its own text does not show with this MuJoCo build); mjr_text then
      // writes into the viewport mjr_label left set, i.e. relative to the box.
      mjr_label(mjrRect{l.x, l.y, l.w, l.h}, mjFONT_NORMAL, "", l.rgba[0], l.rgba[1], l.rgba[2],
                l.rgba[3], l.text_rgb[0], l.text_rgb[1], l.text_rgb[2], &con_);
      mjr_text(mjFONT_NORMAL, l.text.c_str(), &con_, 0.03f, 0.25f, l.text_rgb[0], l.text_rgb[1],
               l.text_rgb[2]);
    }
  }
}

void Renderer::RenderNoReadback(const mjData* d, const CameraSpec& cam,
                                const std::vector<mjvGeom>& extra) {
  Draw(d, cam, extra);
  mjr_finish();
}

Image Renderer::ReadBack() {
  mjrRect viewport = {0, 0, width_, height_};
  mjr_readPixels(buf_.data(), nullptr, viewport, &con_);
  Image img(width_, height_);
  const size_t row = size_t(3) * width_;
  for (int y = 0; y < height_; ++y)
    std::memcpy(img.rgb.data() + size_t(y) * row, buf_.data() + size_t(height_ - 1 - y) * row, row);
  return img;
}

Image Renderer::Render(const mjData* d, const CameraSpec& cam, const std::vector<mjvGeom>& extra,
                       const std::vector<Label>& labels) {
  Draw(d, cam, extra, labels);
  return ReadBack();
}

Image Renderer::RenderFigure(mjvFigure* fig) {
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  mjrRect viewport = {0, 0, width_, height_};
  mjr_rectangle(viewport, 1, 1, 1, 1);
  mjr_figure(viewport, fig, &con_);
  return ReadBack();
}

CameraFrame Renderer::Frame(const mjData* d, const CameraSpec& cam) const {
  CameraFrame f;
  if (!cam.scene_camera.empty()) {
    int id = mj_name2id(m_, mjOBJ_CAMERA, cam.scene_camera.c_str());
    if (id < 0) throw RenderError("the scene has no camera '" + cam.scene_camera + "'");
    const mjtNum* x = d->cam_xpos + 3 * id;
    const mjtNum* R = d->cam_xmat + 9 * id;  // columns: camera x (right), y (up), z (back)
    f.pos_W_m = {x[0], x[1], x[2]};
    f.right_W = {R[0], R[3], R[6]};
    f.up_W = {R[1], R[4], R[7]};
    f.forward_W = -Eigen::Vector3d(R[2], R[5], R[8]);
    f.fovy_deg = m_->cam_fovy[id];
  } else {
    // MuJoCo's free camera (mjv_updateCamera): forward from azimuth and elevation, head at
    // lookat - distance * forward, up in the vertical plane through forward.
    const double a = cam.azimuth_deg * M_PI / 180, e = cam.elevation_deg * M_PI / 180;
    f.forward_W = {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
    f.up_W = {-std::sin(e) * std::cos(a), -std::sin(e) * std::sin(a), std::cos(e)};
    f.right_W = f.forward_W.cross(f.up_W);
    f.pos_W_m = cam.lookat_W_m - cam.distance_m * f.forward_W;
    f.fovy_deg = m_->vis.global.fovy;
  }
  return f;
}

Eigen::Vector2d Renderer::Project(const mjData* d, const CameraSpec& cam,
                                  const Eigen::Vector3d& p_W) const {
  CameraFrame f = Frame(d, cam);
  Eigen::Vector3d v = p_W - f.pos_W_m;
  double z = v.dot(f.forward_W);
  if (z <= 1e-9) return {NAN, NAN};
  double t = std::tan(0.5 * f.fovy_deg * M_PI / 180);
  double xn = v.dot(f.right_W) / (z * t);  // -aspect..aspect
  double yn = v.dot(f.up_W) / (z * t);     // -1..1
  return {0.5 * width_ + xn * 0.5 * height_, 0.5 * height_ - yn * 0.5 * height_};
}

}  // namespace rapr::render
