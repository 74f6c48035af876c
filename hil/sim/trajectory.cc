#include "hil/sim/trajectory.h"

#include <cmath>

#include "plugin/robot/workspace_scan.h"

namespace rapr::sim {

void Quintic(double tau, double* s, double* ds, double* dds) noexcept {
  tau = std::min(1.0, std::max(0.0, tau));
  double t2 = tau * tau, t3 = t2 * tau;
  *s = t3 * (10 - 15 * tau + 6 * t2);
  *ds = 30 * t2 * (1 - 2 * tau + t2);
  *dds = 60 * tau * (1 - 3 * tau + 2 * t2);
}

Trajectory::Trajectory(const Pose& start) : end_(start) {}

Trajectory::Trajectory(const std::vector<Segment>& segments, const Pose& start, double t0_s,
                       const std::vector<Pose>& taught)
    : end_(start), t_(t0_s) {
  for (const Segment& s : segments) {
    switch (s.kind) {
      case Segment::Kind::kMove:
        AddMove(s.to, s.duration_s);
        break;
      case Segment::Kind::kHold:
        AddHold(s.duration_s);
        break;
      case Segment::Kind::kSinusoid: {
        Piece p{Segment::Kind::kSinusoid, t_, t_ + s.duration_s, end_, end_};
        p.axis = s.axis;
        p.amplitude = s.amplitude;
        p.frequency_hz = s.frequency_hz;
        pieces_.push_back(p);
        t_ += s.duration_s;
        break;
      }
      case Segment::Kind::kFourier: {
        Piece p{Segment::Kind::kFourier, t_, t_ + s.duration_s, end_, end_};
        p.fourier = s.fourier;
        pieces_.push_back(p);
        t_ += s.duration_s;
        control::Target last;
        SampleFourier(s.fourier, end_, s.duration_s, &last);
        end_ = last.pose;
        break;
      }
      case Segment::Kind::kReplay:
        for (const Pose& x : taught) {
          AddMove(x, s.replay_segment_s);
          if (s.replay_hold_s > 0) AddHold(s.replay_hold_s);
        }
        break;
    }
  }
}

void Trajectory::AddMove(const Pose& to, double duration_s) {
  Piece p{Segment::Kind::kMove, t_, t_ + duration_s, end_, to};
  Eigen::AngleAxisd aa(Eigen::Matrix3d(to.R_WB * end_.R_WB.transpose()));
  p.rot_axis = aa.axis();
  p.rot_angle = aa.angle();
  pieces_.push_back(p);
  t_ += duration_s;
  end_ = to;
}

void Trajectory::AddHold(double duration_s) {
  pieces_.push_back(Piece{Segment::Kind::kHold, t_, t_ + duration_s, end_, end_});
  t_ += duration_s;
}

void SampleFourier(const FourierSpec& f, const Pose& from, double t, control::Target* target) noexcept {
  const double w = 2 * M_PI * f.base_frequency_hz;
  double v[6] = {0, 0, 0, 0, 0, 0}, d1[6] = {0, 0, 0, 0, 0, 0}, d2[6] = {0, 0, 0, 0, 0, 0};
  for (size_t l = 0; l < f.sin.size(); ++l) {
    const double wl = w * static_cast<double>(l + 1), sn = std::sin(wl * t), cs = std::cos(wl * t);
    for (int c = 0; c < 6; ++c) {
      const double a = f.sin[l][c], b = f.cos[l][c];
      v[c] += a * sn + b * (cs - 1);
      d1[c] += wl * (a * cs - b * sn);
      d2[c] += -wl * wl * (a * sn + b * cs);
    }
  }
  const Vector3d z = Vector3d::UnitZ();
  const robot::Matrix3d Rz = robot::AxisAngle(z, v[5]);
  const robot::Matrix3d Ry = robot::AxisAngle(Vector3d::UnitY(), v[4]);
  const robot::Matrix3d Rx = robot::AxisAngle(Vector3d::UnitX(), v[3]);
  const Vector3d y1 = Rz * Vector3d::UnitY(), x2 = Rz * Ry * Vector3d::UnitX();
  const Vector3d w_zy = d1[5] * z + d1[4] * y1;
  target->pose.p_WP_W = from.p_WP_W + Vector3d(v[0], v[1], v[2]);
  target->pose.R_WB = Rz * Ry * Rx * from.R_WB;
  target->twist << d1[0], d1[1], d1[2], w_zy + d1[3] * x2;
  target->accel.head<3>() = Vector3d(d2[0], d2[1], d2[2]);
  target->accel.tail<3>() = d2[5] * z + d2[4] * y1 + d1[4] * (d1[5] * z).cross(y1) + d2[3] * x2 +
                            d1[3] * w_zy.cross(x2);
}

void Trajectory::Sample(double t, control::Target* target) noexcept {
  target->twist.setZero();
  target->accel.setZero();
  target->pose = end_;
  for (const Piece& p : pieces_) {
    if (t >= p.t1) continue;
    if (t < p.t0) {
      target->pose = p.from;
      return;
    }
    double T = p.t1 - p.t0, tau = (t - p.t0) / T;
    switch (p.kind) {
      case Segment::Kind::kHold:
      case Segment::Kind::kReplay:
        target->pose = p.from;
        return;
      case Segment::Kind::kMove: {
        double s, ds, dds;
        Quintic(tau, &s, &ds, &dds);
        Vector3d dp = p.to.p_WP_W - p.from.p_WP_W;
        target->pose.p_WP_W = p.from.p_WP_W + s * dp;
        target->pose.R_WB = robot::AxisAngle(p.rot_axis, s * p.rot_angle) * p.from.R_WB;
        target->twist.head<3>() = (ds / T) * dp;
        target->twist.tail<3>() = (ds / T) * p.rot_angle * p.rot_axis;
        target->accel.head<3>() = (dds / (T * T)) * dp;
        target->accel.tail<3>() = (dds / (T * T)) * p.rot_angle * p.rot_axis;
        return;
      }
      case Segment::Kind::kFourier:
        SampleFourier(p.fourier, p.from, t - p.t0, target);
        return;
      case Segment::Kind::kSinusoid: {
        double w = 2 * M_PI * p.frequency_hz, tl = t - p.t0;
        double off = 0.5 * p.amplitude * (1 - std::cos(w * tl));
        double rate = 0.5 * p.amplitude * w * std::sin(w * tl);
        double acc = 0.5 * p.amplitude * w * w * std::cos(w * tl);
        target->pose = p.from;
        if (p.axis < 3) {
          target->pose.p_WP_W[p.axis] += off;
        } else {
          target->pose.R_WB = robot::AxisAngle(Vector3d::Unit(p.axis - 3), off) * p.from.R_WB;
        }
        target->twist[p.axis] = rate;
        target->accel[p.axis] = acc;
        return;
      }
    }
  }
}

}  // namespace rapr::sim
