#include "hil/render/report.h"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "hil/render/markers.h"
#include "hil/render/plot.h"
#include "hil/render/robot_scene.h"
#include "hil/render/wall_images.h"
#include "hil/sim/log_reader.h"
#include "hil/sim/scenario.h"

namespace rapr::render {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string Esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string Base64(const std::vector<uint8_t>& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    uint32_t v = (in[i] << 16) | (in[i + 1] << 8) | in[i + 2];
    o += t[v >> 18];
    o += t[(v >> 12) & 63];
    o += t[(v >> 6) & 63];
    o += t[v & 63];
  }
  if (i + 1 == in.size()) {
    uint32_t v = in[i] << 16;
    o += t[v >> 18];
    o += t[(v >> 12) & 63];
    o += "==";
  } else if (i + 2 == in.size()) {
    uint32_t v = (in[i] << 16) | (in[i + 1] << 8);
    o += t[v >> 18];
    o += t[(v >> 12) & 63];
    o += t[(v >> 6) & 63];
    o += '=';
  }
  return o;
}

std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw RenderError(path + ": cannot read");
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

json ReadJson(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw RenderError(path + ": cannot open (is this a run directory of `rapr run`?)");
  try {
    return json::parse(f);
  } catch (const json::exception& e) {
    throw RenderError(path + ": malformed JSON: " + e.what());
  }
}

std::string Num(double v, int prec = 4) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "nan");
  std::ostringstream s;
  s << std::setprecision(prec) << v;
  return s.str();
}

std::string JsonNum(const json& j) {
  if (j.is_null()) return "";
  if (j.is_number()) return Num(j.get<double>(), 6);
  return Esc(j.dump());
}

/// An image in the report: written to report_images/ and embedded.
struct Figure {
  std::string file, caption;
};

class Report {
 public:
  explicit Report(const ReportOptions& o) : o_(o) {}
  ReportResult Run();

 private:
  void Save(const Image& img, const std::string& name, const std::string& caption,
            std::vector<Figure>* into);
  size_t RowAt(double t) const;
  void PlaceAtRow(size_t row);
  void KeyFrames();
  void Plots();
  void Wall();
  void Video();
  void Html();
  bool HasWallPhase() const {
    if (!have_scenario_) return false;
    for (const auto& p : sc_.phases)
      if (p.mode == control::ControlMode::kVirtualWall) return true;
    return false;
  }
  void Tick(const char* what) {
    if (!std::getenv("RAPR_REPORT_TIMING")) return;
    auto now = std::chrono::steady_clock::now();
    std::cerr << "  [timing] " << what << ": " << std::chrono::duration<double>(now - last_).count()
              << " s\n";
    last_ = now;
  }
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();

  ReportOptions o_;
  ReportResult res_;
  json side_, metrics_;
  bool have_scenario_ = false;
  sim::Scenario sc_;
  sim::LogTable log_;
  sim::LogTable qpos_;
  bool have_qpos_ = false;
  std::unique_ptr<RobotScene> rs_;
  std::string img_dir_;
  std::vector<Figure> frames_, plots_, wall_;
  std::string renderer_;
};

void Report::Save(const Image& img, const std::string& name, const std::string& caption,
                  std::vector<Figure>* into) {
  WritePng((fs::path(img_dir_) / name).string(), img);
  into->push_back({name, caption});
}

size_t Report::RowAt(double t) const {
  const auto& ts = log_.col("time_s");
  auto it = std::lower_bound(ts.begin(), ts.end(), t - 1e-9);
  if (it == ts.end()) return ts.size() - 1;
  return size_t(it - ts.begin());
}

void Report::PlaceAtRow(size_t row) {
  const double t = log_.col("time_s")[row];
  if (have_qpos_) {
    const auto& qt = qpos_.col("time_s");
    auto it = std::lower_bound(qt.begin(), qt.end(), t - 1e-9);
    size_t r = it == qt.end() ? qt.size() - 1 : size_t(it - qt.begin());
    if (it != qt.begin() && it != qt.end() && std::abs(qt[r - 1] - t) < std::abs(qt[r] - t)) --r;
    std::vector<double> q(rs_->model()->nq);
    for (int i = 0; i < rs_->model()->nq; ++i) q[i] = qpos_.col("qpos_" + std::to_string(i))[r];
    rs_->placer().SetQpos(rs_->data(), q);
    return;
  }
  if (!PlaceFromLogRow(*rs_, log_, row))
    res_.notes.push_back("forward kinematics failed at t = " + Num(t) + " s; frame at home");
}

void Report::KeyFrames() {
  // Phase ends, and the ends of the trajectory segments inside task phases.
  struct Key {
    double t;
    std::string caption;
  };
  std::vector<Key> keys;
  if (have_scenario_) {
    double t0 = 0;
    for (const auto& ph : sc_.phases) {
      double ts = t0;
      for (size_t k = 0; k < ph.trajectory.size(); ++k) {
        const auto& seg = ph.trajectory[k];
        ts += seg.duration_s;
        if (ts >= t0 + ph.duration_s - 1e-9) break;
        const char* kind = seg.kind == sim::Segment::Kind::kMove       ? "move"
                           : seg.kind == sim::Segment::Kind::kHold     ? "hold"
                           : seg.kind == sim::Segment::Kind::kSinusoid ? "sinusoid"
                                                                       : "replay";
        keys.push_back({ts, "phase '" + ph.name + "', end of segment " + std::to_string(k + 1) +
                                " (" + kind + ")"});
      }
      t0 += ph.duration_s;
      keys.push_back({t0, "end of phase '" + ph.name + "' (" + control::ToString(ph.mode) + ")"});
    }
  } else {
    const auto& ts = log_.col("time_s");
    keys.push_back({ts.back(), "end of the run"});
  }
  const auto& px = log_.col("p_true_x_m");
  const auto& py = log_.col("p_true_y_m");
  const auto& pz = log_.col("p_true_z_m");
  const auto& tx = log_.col("p_target_x_m");
  const auto& ty = log_.col("p_target_y_m");
  const auto& tz = log_.col("p_target_z_m");
  int n = 0;
  for (const auto& k : keys) {
    size_t row = RowAt(k.t);
    PlaceAtRow(row);
    Eigen::Vector3d p(px[row], py[row], pz[row]), tgt(tx[row], ty[row], tz[row]);
    std::vector<mjvGeom> marks{SphereMarker(tgt, 0.012, {0.95f, 0.1f, 0.1f, 0.6f})};
    std::string cap = k.caption + ", t = " + Num(log_.col("time_s")[row], 4) + " s";
    Label title{cap};
    Label key;
    key.overlay = false;
    key.x = 8;
    key.y = 8;
    key.w = 330;
    key.h = 24;
    key.rgba = {0.95f, 0.4f, 0.4f, 0.9f};
    key.text_rgb = {0, 0, 0};
    key.text = "red sphere: target position";
    Image img = rs_->renderer().Render(rs_->data(), OverviewFreeCamera(), marks, {title, key});
    char name[64];
    std::snprintf(name, sizeof name, "frame_%02d.png", n++);
    Save(img, name,
         cap + "; platform at (" + Num(p.x() * 1000, 4) + ", " + Num(p.y() * 1000, 4) + ", " +
             Num(p.z() * 1000, 4) + ") mm, target " + Num((tgt - p).norm() * 1000, 3) + " mm away",
         &frames_);
  }
  res_.key_frames = n;
}

void Report::Plots() {
  Plotter pl(800, 400);
  const auto& t = log_.col("time_s");
  const size_t n = t.size();
  auto pose_err = [&](std::vector<double>* pos_mm, std::vector<double>* ori_deg) {
    const char* c[] = {"x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"};
    std::vector<const std::vector<double>*> a, b;
    for (const char* s : c) {
      a.push_back(&log_.col(std::string("p_target_") + s));
      b.push_back(&log_.col(std::string("p_true_") + s));
    }
    for (size_t i = 0; i < n; ++i) {
      Eigen::Vector3d d((*a[0])[i] - (*b[0])[i], (*a[1])[i] - (*b[1])[i], (*a[2])[i] - (*b[2])[i]);
      pos_mm->push_back(d.norm() * 1000);
      double dot = 0;
      for (int k = 3; k < 7; ++k) dot += (*a[k])[i] * (*b[k])[i];
      ori_deg->push_back(2 * std::acos(std::min(1.0, std::abs(dot))) * 180 / M_PI);
    }
  };
  std::vector<double> e_mm, e_deg;
  pose_err(&e_mm, &e_deg);
  {
    PlotSpec s;
    s.title = "tracking error |p* - p| [mm] (target - true platform position)";
    s.xlabel = "time [s]";
    s.series = {{"position error [mm]", t, e_mm, {0.1f, 0.3f, 0.85f}}};
    s.ymin = 0;
    s.ymax = std::max(1.0, *std::max_element(e_mm.begin(), e_mm.end()) * 1.05);
    Save(pl.Plot(s), "plot_tracking_position.png", "position tracking error", &plots_);
    s.title = "orientation error angle(R*^T R) [deg]";
    s.series = {{"orientation error [deg]", t, e_deg, {0.85f, 0.35f, 0.1f}}};
    s.ymax = std::max(1.0, *std::max_element(e_deg.begin(), e_deg.end()) * 1.05);
    Save(pl.Plot(s), "plot_tracking_orientation.png", "orientation tracking error", &plots_);
  }
  {
    PlotSpec s;
    s.title = "commanded joint torques tau_cmd [N m], red: controller limit +-" +
              Num(rs_->description().actuation.joint_torque_limit_Nm) + " N m";
    s.xlabel = "time [s]";
    auto names = robot::JointNames(rs_->description());
    const float pal[9][3] = {{0.12f, 0.47f, 0.71f}, {0.17f, 0.63f, 0.17f}, {0.58f, 0.40f, 0.74f},
                             {0.55f, 0.34f, 0.29f}, {0.89f, 0.47f, 0.76f}, {0.5f, 0.5f, 0.5f},
                             {0.74f, 0.74f, 0.13f}, {0.09f, 0.75f, 0.81f}, {1.0f, 0.5f, 0.05f}};
    double peak = 0;
    for (int k = 0; k < 9; ++k) {
      const auto& y = log_.col("tau_cmd_" + names[k] + "_Nm");
      for (double v : y) peak = std::max(peak, std::abs(v));
      s.series.push_back({names[k], t, y, {pal[k][0], pal[k][1], pal[k][2]}});
    }
    const double lim = rs_->description().actuation.joint_torque_limit_Nm;
    s.series.push_back({"limit", {t.front(), t.back()}, {lim, lim}, {0.9f, 0.1f, 0.1f}});
    s.series.push_back({"", {t.front(), t.back()}, {-lim, -lim}, {0.9f, 0.1f, 0.1f}});
    s.ymin = -std::max(lim, peak) * 1.1;
    s.ymax = std::max(lim, peak) * 1.1;
    Plotter tall(800, 600);  // room for the eleven legend entries
    Save(tall.Plot(s), "plot_torques.png", "commanded joint torques against the controller limit",
         &plots_);
  }
  {
    PlotSpec s;
    s.title = "handle force (F/T sensor, world frame) [N]";
    s.xlabel = "time [s]";
    s.series = {{"F_x", t, log_.col("ft_fx_N"), {0.85f, 0.2f, 0.15f}},
                {"F_y", t, log_.col("ft_fy_N"), {0.15f, 0.65f, 0.2f}},
                {"F_z", t, log_.col("ft_fz_N"), {0.15f, 0.3f, 0.85f}}};
    Save(pl.Plot(s), "plot_handle_force.png", "handle force", &plots_);
  }
  {
    PlotSpec s;
    s.title = "drive state and saturation [-]";
    s.xlabel = "time [s]";
    std::vector<double> sat, satflag, fault, drives;
    const auto& scale = log_.col("saturation_scale");
    const auto& flags = log_.col("controller_flags");
    const auto& mask = log_.col("drive_fault_mask");
    for (size_t i = 0; i < n; ++i) {
      auto f = static_cast<uint32_t>(flags[i]);
      satflag.push_back((f & 1u) ? 1.0 : 0.0);
      fault.push_back((f & 2u) ? 1.0 : 0.0);
      drives.push_back(__builtin_popcount(static_cast<uint32_t>(mask[i])));
    }
    s.series = {{"saturation scale (1 = none)", t, scale, {0.1f, 0.3f, 0.85f}},
                {"torque limit hit (flag)", t, satflag, {0.9f, 0.5f, 0.1f}},
                {"controller fault (flag)", t, fault, {0.85f, 0.1f, 0.1f}},
                {"drives in fault (count)", t, drives, {0.4f, 0.4f, 0.4f}}};
    double top = 1.1;
    for (double v : drives) top = std::max(top, v + 0.5);
    s.ymin = -0.1;
    s.ymax = top;
    Save(pl.Plot(s), "plot_drive_state.png", "drive state and saturation", &plots_);
  }
  if (HasWallPhase()) {
    PlotSpec s;
    s.title = "virtual wall: penetration beyond the cylinder [mm] and horizontal handle force [N]";
    s.xlabel = "time [s]";
    std::vector<double> pen, f;
    const auto& x = log_.col("p_true_x_m");
    const auto& y = log_.col("p_true_y_m");
    const auto& fx = log_.col("ft_fx_N");
    const auto& fy = log_.col("ft_fy_N");
    for (size_t i = 0; i < n; ++i) {
      pen.push_back(((Eigen::Vector2d(x[i], y[i]) - sc_.controller.wall.centre_xy_m).norm() -
                     sc_.controller.wall.radius_m) *
                    1000);
      f.push_back(std::hypot(fx[i], fy[i]));
    }
    s.series = {{"penetration [mm] (negative: inside)", t, pen, {0.85f, 0.15f, 0.1f}},
                {"|F_xy| [N]", t, f, {0.1f, 0.3f, 0.85f}},
                {"wall", {t.front(), t.back()}, {0, 0}, {0.5f, 0.5f, 0.5f}}};
    Save(pl.Plot(s), "plot_wall.png", "virtual wall over time", &plots_);
  }
  res_.plots = int(plots_.size());
}

void Report::Wall() {
  if (!HasWallPhase()) return;
  WallGeometry g;
  g.centre_xy_m = sc_.controller.wall.centre_xy_m;
  g.radius_m = sc_.controller.wall.radius_m;
  WallTrace tr = WallTraceFromLog(log_, g);
  Plotter pl(800, 400);
  for (const auto& w : WriteWallImages(*rs_, pl, log_, tr, img_dir_))
    wall_.push_back({w.file, w.caption});
}

bool IsExecutable(const std::string& p) { return ::access(p.c_str(), X_OK) == 0; }

}  // namespace

bool ProgramAvailable(const std::string& program) {
  if (program.find('/') != std::string::npos) return IsExecutable(program);
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && IsExecutable(dir + "/" + program)) return true;
  return false;
}

namespace {

void Report::Video() {
  std::string ff = o_.ffmpeg;
  if (const char* e = std::getenv("RAPR_FFMPEG"); e && *e) ff = e;
  if (!ProgramAvailable(ff))
    throw RenderError("--video: ffmpeg not found ('" + ff +
                      "'): install Debian's ffmpeg (apt-get install ffmpeg); report.html was "
                      "written without the video");
  const std::string out = (fs::path(o_.run_dir) / "run.mp4").string();
  const std::string cmd = "'" + ff + "' -y -loglevel error -f rawvideo -pix_fmt rgb24 -s " +
                          std::to_string(o_.width) + "x" + std::to_string(o_.height) + " -r " +
                          Num(o_.video_fps) + " -i - -c:v libx264 -pix_fmt yuv420p '" + out + "'";
  FILE* p = popen(cmd.c_str(), "w");
  if (!p) throw RenderError("--video: cannot start ffmpeg");
  const auto& ts = log_.col("time_s");
  rs_->Reset();
  int frames = 0;
  for (double t = ts.front(); t <= ts.back() + 1e-9; t += 1.0 / o_.video_fps) {
    size_t row = RowAt(t);
    PlaceAtRow(row);
    Image img = rs_->renderer().Render(rs_->data(), OverviewFreeCamera(), {},
                                       {Label{"t = " + Num(ts[row], 3) + " s"}});
    if (std::fwrite(img.rgb.data(), 1, img.rgb.size(), p) != img.rgb.size()) break;
    ++frames;
  }
  int rc = pclose(p);
  if (rc != 0) throw RenderError("--video: ffmpeg failed (exit " + std::to_string(rc) + ")");
  res_.video_path = out;
  res_.notes.push_back("video: " + std::to_string(frames) + " frames at " + Num(o_.video_fps) +
                       " fps");
}

void Report::Html() {
  std::ostringstream h;
  const std::string name = side_.value("scenario", std::string("run"));
  const bool hold = metrics_.value("assertions_hold", false);
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>rapr report: "
    << Esc(name) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:2em;max-width:1400px;color:#222}"
    << "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px "
       "8px;text-align:left}"
    << ".ok{color:#070;font-weight:bold}.bad{color:#b00;font-weight:bold}"
    << ".grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(420px,1fr));gap:12px}"
    << "figure{margin:0}figure img{width:100%;border:1px solid #ccc}figcaption{font-size:90%}"
    << "</style></head><body>\n";
  h << "<h1>rapr run: " << Esc(name) << " &mdash; <span class=\"" << (hold ? "ok" : "bad") << "\">"
    << (hold ? "assertions hold" : "ASSERTIONS FAILED") << "</span></h1>\n";
  h << "<p>" << Esc(side_.value("description", std::string())) << "</p>\n<table>";
  auto row = [&](const std::string& k, const std::string& v) {
    h << "<tr><th>" << Esc(k) << "</th><td>" << Esc(v) << "</td></tr>";
  };
  row("scenario file", side_.value("scenario_file", std::string("?")));
  row("robot file", side_.value("robot_file", std::string("?")));
  row("scene file", side_.value("scene_file", std::string("?")));
  row("drives", side_.value("drives", std::string("?")));
  row("ticks", std::to_string(log_.rows()) + " of " + std::to_string(side_.value("period_us", 0)) +
                   " us (" + Num(log_.col("time_s").back(), 5) + " s)");
  row("MuJoCo", std::to_string(side_.value("mujoco_version", 0)));
  row("completed", metrics_.value("completed", false) ? "yes" : "no");
  if (!metrics_.value("error", std::string()).empty()) row("error", metrics_["error"]);
  h << "</table>\n";
  if (have_scenario_) {
    h << "<h2>Phases</h2><table><tr><th>phase</th><th>mode</th><th>duration [s]</th><th>"
         "trajectory segments</th></tr>";
    for (const auto& p : sc_.phases)
      h << "<tr><td>" << Esc(p.name) << "</td><td>" << control::ToString(p.mode) << "</td><td>"
        << Num(p.duration_s) << "</td><td>" << p.trajectory.size() << "</td></tr>";
    h << "</table>\n";
  }
  h << "<h2>Assertions</h2><table><tr><th>metric</th><th>value</th><th>min</th><th>max</th>"
       "<th></th></tr>";
  if (metrics_.contains("assertions"))
    for (const auto& a : metrics_["assertions"]) {
      bool ok = a.value("pass", false);
      h << "<tr><td>" << Esc(a.value("metric", std::string())) << "</td><td>" << JsonNum(a["value"])
        << "</td><td>" << JsonNum(a["min"]) << "</td><td>" << JsonNum(a["max"])
        << "</td><td class=\"" << (ok ? "ok\">ok" : "bad\">FAILED") << "</td></tr>";
    }
  h << "</table>\n<h2>Metrics</h2><table><tr><th>metric</th><th>value</th></tr>";
  if (metrics_.contains("metrics"))
    for (auto it = metrics_["metrics"].begin(); it != metrics_["metrics"].end(); ++it)
      h << "<tr><td>" << Esc(it.key()) << "</td><td>" << JsonNum(it.value()) << "</td></tr>";
  h << "</table>\n";
  auto section = [&](const std::string& title, const std::string& text,
                     const std::vector<Figure>& figs) {
    if (figs.empty()) return;
    h << "<h2>" << Esc(title) << "</h2>\n<p>" << Esc(text) << "</p>\n<div class=\"grid\">\n";
    for (const auto& f : figs) {
      h << "<figure><img alt=\"" << Esc(f.caption) << "\" src=\"data:image/png;base64,"
        << Base64(ReadBytes((fs::path(img_dir_) / f.file).string())) << "\"><figcaption>"
        << Esc(f.caption) << " (<code>report_images/" << Esc(f.file)
        << "</code>)</figcaption></figure>\n";
      ++res_.images;
    }
    h << "</div>\n";
  };
  section("Key frames",
          std::string("The robot at the end of each phase and trajectory segment, ") +
              (have_qpos_ ? "replayed from MuJoCo's qpos logged in qpos.csv."
                          : "placed by forward kinematics of the logged joint angles q_true (the "
                            "run has no qpos.csv; the passive joints are solved, not logged)."),
          frames_);
  section("Plots", "From log.csv; units in the titles.", plots_);
  section("Virtual wall", "Platform path, handle force and the deepest penetration.", wall_);
  if (!res_.video_path.empty())
    h << "<h2>Video</h2><video controls width=\"640\" src=\""
      << Esc(fs::path(res_.video_path).filename().string()) << "\"></video>\n";
  h << "<hr><p style=\"font-size:85%\">Made by <code>rapr report</code>, rendered offscreen with "
       "OSMesa ("
    << Esc(renderer_) << ") and MuJoCo " << Esc(mj_versionString()) << ".</p>\n</body></html>\n";
  std::ofstream f(res_.html_path);
  f << h.str();
  if (!f.good()) throw RenderError(res_.html_path + ": cannot write the report");
}

ReportResult Report::Run() {
  auto t0 = std::chrono::steady_clock::now();
  const fs::path dir(o_.run_dir);
  if (!fs::is_directory(dir)) throw RenderError(o_.run_dir + ": no such run directory");
  res_.html_path = o_.html_path.empty() ? (dir / "report.html").string() : o_.html_path;
  side_ = ReadJson((dir / "log.json").string());
  metrics_ = ReadJson((dir / "metrics.json").string());
  img_dir_ = (dir / "report_images").string();
  std::error_code ec;
  fs::create_directories(img_dir_, ec);
  {
    std::ofstream probe(fs::path(img_dir_) / ".probe");
    if (ec || !probe)
      throw RenderError(img_dir_ + ": cannot write into the run directory (" +
                        (ec ? ec.message() : "permission denied") + ")");
  }
  fs::remove(fs::path(img_dir_) / ".probe", ec);
  const std::string scenario_file = side_.value("scenario_file", std::string());
  if (!scenario_file.empty() && fs::exists(scenario_file)) {
    sc_ = sim::LoadScenario(scenario_file, o_.source_dir);
    have_scenario_ = true;
  } else {
    res_.notes.push_back("scenario file '" + scenario_file +
                         "' not found: no phases, key frame at the end only, no wall images");
  }
  Tick("json");
  log_ = sim::ReadLog(o_.run_dir);
  Tick("log");
  if (log_.rows() == 0) throw RenderError(log_.path + ": the log has no rows");
  if (const std::string qp = sim::ResolveLogPath(o_.run_dir, "qpos"); fs::exists(qp)) {
    qpos_ = sim::ReadLog(qp);
    have_qpos_ = qpos_.rows() > 0 && qpos_.has("qpos_0");
  }
  res_.replayed_qpos = have_qpos_;
  std::string scene = side_.value("scene_file", std::string());
  if (scene.empty() || !fs::exists(scene)) scene = o_.source_dir + "/scenes/rapr9.xml";
  // The plant's robot (an as-built plant may differ from the controller's model).
  rs_ = std::make_unique<RobotScene>(
      scene, side_.value("plant_robot_file", side_.value("robot_file", std::string())), o_.width,
      o_.height);
  renderer_ = Renderer::GlRendererString();
  Tick("scene + GL context");
  KeyFrames();
  Tick("key frames");
  Plots();
  Tick("plots");
  Wall();
  Tick("wall");
  std::string video_error;
  if (o_.video) {
    try {
      Video();
    } catch (const RenderError& e) {
      video_error = e.what();
    }
  }
  Tick("video");
  Html();
  Tick("html");
  res_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!video_error.empty()) throw RenderError(video_error);
  return res_;
}

}  // namespace

ReportResult WriteReport(const ReportOptions& options) { return Report(options).Run(); }

int ReportCommand(const std::string& dir, const std::string& out, const std::string& source_dir,
                  const std::string& junit, bool write_html, bool video, int width, int height) {
  try {
    if (!junit.empty()) {
      WriteJUnit(dir, junit);
      std::cout << "junit: " << junit << "\n";
    }
    if (!write_html) return 0;
    ReportOptions o;
    o.run_dir = dir;
    o.html_path = out;
    o.source_dir = source_dir;
    o.video = video;
    o.width = width;
    o.height = height;
    ReportResult r = WriteReport(o);
    std::cout << "report: " << r.html_path << " (" << r.images << " images: " << r.key_frames
              << " key frames "
              << (r.replayed_qpos ? "replayed from qpos.csv" : "placed by FK of q_true") << ", "
              << r.plots << " plots) in " << std::fixed << std::setprecision(2) << r.seconds
              << " s\n";
    for (const auto& n : r.notes) std::cout << "  note: " << n << "\n";
    if (!r.video_path.empty()) std::cout << "video: " << r.video_path << "\n";
    return 0;
  } catch (const RenderError& e) {
    std::cerr << "rapr: report: " << e.what() << "\n";
    return 3;
  } catch (const sim::LogReadError& e) {
    std::cerr << "rapr: report: " << e.what() << "\n";
    return 2;
  } catch (const sim::ScenarioError& e) {
    std::cerr << "rapr: report: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rapr: report: " << e.what() << "\n";
    return 3;
  }
}

void WriteJUnit(const std::string& run_dir, const std::string& junit_path) {
  json side = ReadJson((fs::path(run_dir) / "log.json").string());
  json m = ReadJson((fs::path(run_dir) / "metrics.json").string());
  const std::string name = side.value("scenario", std::string("run"));
  int n = 0, failures = 0;
  std::ostringstream cases;
  if (m.contains("assertions"))
    for (const auto& a : m["assertions"]) {
      ++n;
      const std::string metric = a.value("metric", std::string("?"));
      cases << "    <testcase classname=\"rapr.scenario." << Esc(name) << "\" name=\""
            << Esc(metric) << "\">";
      if (!a.value("pass", false)) {
        ++failures;
        cases << "\n      <failure message=\"" << Esc(metric) << " = " << JsonNum(a["value"])
              << " not in [" << JsonNum(a["min"]) << ", " << JsonNum(a["max"])
              << "]\" type=\"assertion\"/>\n    ";
      }
      cases << "</testcase>\n";
    }
  const bool completed = m.value("completed", false);
  if (!completed) {
    ++n;
    ++failures;
    cases << "    <testcase classname=\"rapr.scenario." << Esc(name)
          << "\" name=\"run_completed\">\n      <failure message=\""
          << Esc(m.value("error", std::string("the run did not complete")))
          << "\" type=\"error\"/>\n    </testcase>\n";
  }
  std::ofstream f(junit_path);
  f << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n  <testsuite "
       "name=\"rapr.scenario."
    << Esc(name) << "\" tests=\"" << n << "\" failures=\"" << failures << "\" errors=\"0\">\n"
    << cases.str() << "  </testsuite>\n</testsuites>\n";
  if (!f.good()) throw RenderError(junit_path + ": cannot write the JUnit file");
}

}  // namespace rapr::render
