// Task-mode target trajectories: quintic point-to-point moves (position straight line, orientation
// about a fixed base-frame axis), holds, smooth-start sinusoids, and replays of taught poses.
// Sample() is noexcept and allocates nothing (it runs in the tick).
#pragma once

#include <vector>

#include "hil/sim/scenario.h"
#include "plugin/mujoco/hil_plugin.h"

namespace rapr::sim {

/// Quintic time scaling s(tau), tau in [0, 1]: s, ds/dtau, d2s/dtau2.
void Quintic(double tau, double* s, double* ds, double* dds) noexcept;

/// The pose, twist and acceleration of a Fourier segment at time t from its start pose `from`
/// (FourierSpec). noexcept, no allocation: used by the tick and by `rapr excite`.
void SampleFourier(const FourierSpec& f, const Pose& from, double t_s,
                   control::Target* target) noexcept;

class Trajectory final : public plugin::TargetSource {
 public:
  /// A target that holds `start` for ever.
  explicit Trajectory(const Pose& start);
  /// The phase's segments from `start` at bench time `t0_s`; kReplay segments go through `taught`.
  Trajectory(const std::vector<Segment>& segments, const Pose& start, double t0_s,
             const std::vector<Pose>& taught);

  void Sample(double t_s, control::Target* target) noexcept override;
  /// The pose at the end.
  const Pose& final_pose() const noexcept { return end_; }

 private:
  struct Piece {
    Segment::Kind kind;
    double t0, t1;
    Pose from, to;
    Vector3d rot_axis = Vector3d::UnitZ();
    double rot_angle = 0;
    int axis = 0;
    double amplitude = 0, frequency_hz = 0;
    FourierSpec fourier{};  // kFourier (copied at construction)
  };
  void AddMove(const Pose& to, double duration_s);
  void AddHold(double duration_s);

  std::vector<Piece> pieces_;
  Pose end_;
  double t_ = 0;
};

}  // namespace rapr::sim
