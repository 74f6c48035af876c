#include "hil/render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hil/render/offscreen.h"
#include "plugin/scene/mjcf_io.h"

namespace rapr::render {

struct Plotter::Impl {
  mjModel* m = nullptr;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<mjvFigure> fig = std::make_unique<mjvFigure>();
};

Plotter::Plotter(int width, int height) : impl_(std::make_unique<Impl>()) {
  std::string err;
  impl_->m = scene::LoadMjcfString("<mujoco><worldbody/></mujoco>", "plot", &err);
  if (!impl_->m) throw RenderError("plot model: " + err);
  try {
    impl_->renderer = std::make_unique<Renderer>(impl_->m, width, height, 4);
  } catch (...) {
    mj_deleteModel(impl_->m);
    throw;
  }
}

Plotter::~Plotter() {
  impl_->renderer.reset();
  if (impl_->m) mj_deleteModel(impl_->m);
}

Series Decimate(const Series& s, size_t max_points) {
  const size_t n = std::min(s.x.size(), s.y.size());
  if (n <= max_points) return s;
  Series o = s;
  o.x.clear();
  o.y.clear();
  const size_t buckets = max_points / 2;
  for (size_t b = 0; b < buckets; ++b) {
    size_t i0 = b * n / buckets, i1 = std::max(i0 + 1, (b + 1) * n / buckets);
    size_t imin = i0, imax = i0;
    for (size_t i = i0; i < i1; ++i) {
      if (s.y[i] < s.y[imin]) imin = i;
      if (s.y[i] > s.y[imax]) imax = i;
    }
    size_t a = std::min(imin, imax), c = std::max(imin, imax);
    o.x.push_back(s.x[a]);
    o.y.push_back(s.y[a]);
    if (c != a) {
      o.x.push_back(s.x[c]);
      o.y.push_back(s.y[c]);
    }
  }
  return o;
}

Image Plotter::Plot(const PlotSpec& spec) {
  if (spec.series.empty()) throw RenderError("plot '" + spec.title + "': no data");
  if (spec.series.size() > mjMAXLINE)
    throw RenderError("plot '" + spec.title + "': more than 100 series");
  mjvFigure& f = *impl_->fig;
  mjv_defaultFigure(&f);
  f.flg_legend = spec.legend ? 1 : 0;
  f.flg_ticklabel[0] = f.flg_ticklabel[1] = 1;
  f.flg_extend = 0;
  f.linewidth = 2.0f;
  f.gridwidth = 1.0f;
  f.gridsize[0] = spec.grid_x;
  f.gridsize[1] = spec.grid_y;
  const float grid[3] = {0.75f, 0.75f, 0.75f}, text[3] = {0.05f, 0.05f, 0.05f};
  std::memcpy(f.gridrgb, grid, sizeof grid);
  std::memcpy(f.textrgb, text, sizeof text);
  const float fig_rgba[4] = {1, 1, 1, 1}, pane[4] = {1, 1, 1, 1}, legend[4] = {1, 1, 1, 0.3f};
  std::memcpy(f.figurergba, fig_rgba, sizeof fig_rgba);
  std::memcpy(f.panergba, pane, sizeof pane);
  std::memcpy(f.legendrgba, legend, sizeof legend);
  std::snprintf(f.title, sizeof f.title, "%s", spec.title.c_str());
  std::snprintf(f.xlabel, sizeof f.xlabel, "%s", spec.xlabel.c_str());
  std::snprintf(f.xformat, sizeof f.xformat, "%s", spec.xformat.c_str());
  std::snprintf(f.yformat, sizeof f.yformat, "%s", spec.yformat.c_str());
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  bool any = false;
  for (size_t l = 0; l < spec.series.size(); ++l) {
    Series s = Decimate(spec.series[l], mjMAXLINEPNT);
    std::snprintf(f.linename[l], sizeof f.linename[l], "%s", s.name.c_str());
    for (int c = 0; c < 3; ++c) f.linergb[l][c] = s.rgb[c];
    int n = 0;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()) && n < mjMAXLINEPNT; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      f.linedata[l][2 * n] = float(s.x[i]);
      f.linedata[l][2 * n + 1] = float(s.y[i]);
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
      ++n;
    }
    f.linepnt[l] = n;
    any |= n > 0;
  }
  if (!any) throw RenderError("plot '" + spec.title + "': no finite data");
  if (spec.xmin < spec.xmax) {
    x0 = spec.xmin;
    x1 = spec.xmax;
  }
  if (spec.ymin < spec.ymax) {
    y0 = spec.ymin;
    y1 = spec.ymax;
  } else {
    double pad = 0.05 * (y1 - y0);
    if (!(pad > 0)) pad = std::max(1e-9, 0.05 * std::abs(y0)) + 1e-9;
    y0 -= pad;
    y1 += pad;
  }
  if (!(x1 > x0)) x1 = x0 + 1;
  f.range[0][0] = float(x0);
  f.range[0][1] = float(x1);
  f.range[1][0] = float(y0);
  f.range[1][1] = float(y1);
  Image img = impl_->renderer->RenderFigure(&f);
  if (spec.equal_aspect) {
    // mjr_figure reports the pane's size in pixels; widen x to match y's scale and draw again.
    double px_w = f.xaxispixel[1] - f.xaxispixel[0], px_h = f.yaxispixel[1] - f.yaxispixel[0];
    if (px_w > 0 && px_h > 0) {
      double half = 0.5 * (y1 - y0) * px_w / px_h, mid = 0.5 * (x0 + x1);
      f.range[0][0] = float(mid - half);
      f.range[0][1] = float(mid + half);
      img = impl_->renderer->RenderFigure(&f);
    }
  }
  return img;
}

}  // namespace rapr::render
