// Headless rendering of a MuJoCo 2.2 scene: an OSMesa context (software, no display, no GPU),
// MuJoCo's offscreen framebuffer (mjr_setBuffer mjFB_OFFSCREEN) with multisampling, readback with
// the rows flipped to top-down, scene cameras and free cameras, extra mjvGeom markers, and the
// camera maths (world point -> pixel) the image tests check the renders against.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "hil/render/image.h"

namespace rapr::render {

/// A camera: one of the model's cameras by name, or a free camera (MuJoCo's mjCAMERA_FREE:
/// look-at point, distance, azimuth and elevation in degrees, vertical field of view
/// m->vis.global.fovy).
struct CameraSpec {
  std::string scene_camera;  ///< non-empty: the model's camera of that name
  Eigen::Vector3d lookat_W_m = Eigen::Vector3d(0, 0, 0.3);
  double distance_m = 1.4;
  double azimuth_deg = -60;
  double elevation_deg = -25;  ///< MuJoCo's sign: negative looks down

  static CameraSpec Scene(const std::string& name) {
    CameraSpec c;
    c.scene_camera = name;
    return c;
  }
  static CameraSpec Free(const Eigen::Vector3d& lookat, double distance_m, double azimuth_deg,
                         double elevation_deg) {
    CameraSpec c;
    c.lookat_W_m = lookat;
    c.distance_m = distance_m;
    c.azimuth_deg = azimuth_deg;
    c.elevation_deg = elevation_deg;
    return c;
  }
};

/// Text drawn over a render: an overlay box at a corner (mjr_overlay), or a coloured box with text
/// (mjr_label; legend entries) at pixel rectangle (x, y, w, h) from the bottom-left corner.
struct Label {
  std::string text;
  bool overlay = true;           ///< true: boxed text at `gridpos`; false: mjr_label at the rect
  int gridpos = mjGRID_TOPLEFT;  ///< mjtGridPos
  int x = 0, y = 0, w = 200, h = 24;
  std::array<float, 4> rgba = {0.2f, 0.2f, 0.2f, 0.8f};  ///< box colour (mjr_label)
  std::array<float, 3> text_rgb = {1, 1, 1};
};

/// A legend entry: black text on a box of colour `rgba` at pixel rect (x, y, w, h) (mjr_label).
inline Label LegendLabel(std::string text, const std::array<float, 4>& rgba, int x, int y, int w,
                         int h) {
  Label l;
  l.text = std::move(text);
  l.overlay = false;
  l.x = x;
  l.y = y;
  l.w = w;
  l.h = h;
  l.rgba = rgba;
  l.text_rgb = {0, 0, 0};
  return l;
}

/// The camera's frame: position, unit forward / up / right axes (world), vertical field of view.
struct CameraFrame {
  Eigen::Vector3d pos_W_m, forward_W, up_W, right_W;
  double fovy_deg = 45;
};

/// Renders one model. Not thread-safe; one OpenGL (OSMesa) context per process, made current by the
/// first Renderer. The model's vis.global.offwidth/offheight and vis.quality.offsamples are set to
/// the requested size and samples before MuJoCo's context is made.
class Renderer {
 public:
  /// @throws RenderError when OSMesa cannot be loaded (the message names the package to install)
  /// or MuJoCo's offscreen buffer cannot be made. `m` must outlive the renderer.
  Renderer(mjModel* m, int width, int height, int samples = 4, int font_scale = mjFONTSCALE_100);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  mjvOption& option() { return opt_; }
  mjvScene& scene() { return scn_; }
  mjrContext& context() { return con_; }
  /// Shadows and floor reflection: off by default. On llvmpipe they cost 3-5x the frame (the shadow
  /// pass and the mirrored second pass); `rapr render --shadows` turns them on.
  void SetShadowsAndReflection(bool on) {
    scn_.flags[mjRND_SHADOW] = on;
    scn_.flags[mjRND_REFLECTION] = on;
  }

  /// Renders `d` (call mj_forward or mj_kinematics + mj_camlight first) seen from `cam`, with
  /// `extra` geoms appended to the scene (markers: spheres, arrows, transparent cylinders, ...).
  /// @throws RenderError for an unknown camera name or when the scene has no room for `extra`.
  Image Render(const mjData* d, const CameraSpec& cam, const std::vector<mjvGeom>& extra = {},
               const std::vector<Label>& labels = {});
  /// Renders the scene only into the offscreen buffer (no readback), for benchmarks.
  void RenderNoReadback(const mjData* d, const CameraSpec& cam,
                        const std::vector<mjvGeom>& extra = {});
  /// Reads the offscreen buffer back (rows flipped to top-down).
  Image ReadBack();
  /// Draws a MuJoCo figure (mjr_figure) over the whole image, on a white background.
  Image RenderFigure(mjvFigure* fig);

  /// The camera's frame, from the model's camera (d->cam_xpos, d->cam_xmat, m->cam_fovy) or from
  /// the free camera's look-at / distance / azimuth / elevation (independent of the GL pipeline).
  /// @throws RenderError for an unknown camera name.
  CameraFrame Frame(const mjData* d, const CameraSpec& cam) const;
  /// Where world point p lands in the image: pixel coordinates, x to the right, y down, (0, 0) the
  /// top-left corner of the top-left pixel (so pixel (i, j) has its centre at (i + 0.5, j + 0.5)).
  /// Symmetric perspective with the vertical field of view and the image's aspect ratio.
  Eigen::Vector2d Project(const mjData* d, const CameraSpec& cam, const Eigen::Vector3d& p_W) const;

  /// GL_RENDERER and GL_VERSION of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) | 4.5
  /// (Compatibility Profile) Mesa 22.3.6".
  static std::string GlRendererString();

 private:
  void SetCamera(const mjData* d, const CameraSpec& cam);
  void Draw(const mjData* d, const CameraSpec& cam, const std::vector<mjvGeom>& extra,
            const std::vector<Label>& labels = {});
  mjModel* m_;
  int width_, height_;
  mjvScene scn_;
  mjvCamera cam_;
  mjvOption opt_;
  mjrContext con_;
  mjvPerturb pert_;
  std::vector<uint8_t> buf_;
};

/// Loads OSMesa and makes its context current (once per process); a no-op afterwards.
/// @throws RenderError naming the library and the package to install.
void EnsureGlContext();

}  // namespace rapr::render
