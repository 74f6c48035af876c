// Line plots with axes, tick labels, units and a legend, drawn by MuJoCo's mjr_figure into an
// offscreen image (no Python, no extra library). Units go in the title ("... [mm]") and x label.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "hil/render/image.h"

namespace rapr::render {

struct Series {
  std::string name;  ///< legend text
  std::vector<double> x, y;
  std::array<float, 3> rgb = {0.1f, 0.3f, 0.8f};
};

struct PlotSpec {
  std::string title;   ///< with the unit of y, e.g. "tracking error |p* - p| [mm]"
  std::string xlabel;  ///< with its unit, e.g. "time [s]"
  std::vector<Series> series;
  /// Axis ranges; min >= max means automatic (from the data).
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  int grid_x = 6, grid_y = 5;
  bool legend = true;
  /// Widen the x range so one unit is as long on both axes (polar plots); needs x and y ranges.
  bool equal_aspect = false;
  std::string xformat = "%.3g", yformat = "%.3g";
};

/// Draws plots into images of one size. Uses its own tiny MuJoCo model for the fonts.
class Plotter {
 public:
  /// @throws RenderError (no OSMesa, ...).
  Plotter(int width, int height);
  ~Plotter();
  /// Series longer than MuJoCo's 1000 points per line are reduced by min/max buckets (peaks kept).
  /// At most 100 series. @throws RenderError when the spec has no data or too many series.
  Image Plot(const PlotSpec& spec);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Series with at most `max_points` points: min and max of each of max_points/2 buckets, in order.
Series Decimate(const Series& s, size_t max_points);

}  // namespace rapr::render
