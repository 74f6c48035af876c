// `rapr bench model`: the cost of one controller tick (kinematics + dynamics + impedance law (17) +
// torque distribution (18)) and each part's share, with the heap allocations per tick, against
// baselines measured in the same run (a 6x6 LLT solve and a 9x6 matrix-vector product).
//
// Timing: the parts, the full tick and the baselines run in interleaved batches (round robin, so
// that the machine's noise hits them alike); each figure is the median over batches of the batch's
// mean time per call. Inputs cycle through 64 states near home so that nothing is constant-folded.
//
// Allocation counting: malloc, calloc, realloc, memalign, aligned_alloc and posix_memalign are
// interposed here (weak definitions forwarding to glibc's __libc_* entry points) and counted per
// thread. Every operator new ends in one of them, so C and C++ allocations are both seen; the cost
// is one thread-local increment per allocation, nothing on an allocation-free path. Being weak, a
// stronger interposer elsewhere in `rapr` wins without a link error; the bench then probes, notices
// that it cannot count and says so instead of printing 0.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <Eigen/Cholesky>

#include "hil/cli/command_registry.h"
#include "hil/cli/robot_analysis.h"
#include "hil/heap_interpose.h"
#include "plugin/control/controller.h"
#include "plugin/control/impedance.h"
#include "plugin/control/torque_distribution.h"
#include "plugin/robot/dynamics.h"
#include "plugin/robot/kinematics.h"

namespace {
__thread uint64_t t_bench_model_allocs = 0;  // plain TLS: no constructor, safe inside malloc
}  // namespace

#ifndef RAPR_HEAP_TSAN
extern "C" {
__attribute__((weak)) void* malloc(size_t n) {
  ++t_bench_model_allocs;
  return __libc_malloc(n);
}
__attribute__((weak)) void* calloc(size_t a, size_t b) {
  ++t_bench_model_allocs;
  return __libc_calloc(a, b);
}
__attribute__((weak)) void* realloc(void* p, size_t n) {
  ++t_bench_model_allocs;
  return __libc_realloc(p, n);
}
__attribute__((weak)) void* memalign(size_t align, size_t n) {
  ++t_bench_model_allocs;
  return __libc_memalign(align, n);
}
__attribute__((weak)) void* aligned_alloc(size_t align, size_t n) {
  ++t_bench_model_allocs;
  return __libc_memalign(align, n);
}
__attribute__((weak)) int posix_memalign(void** out, size_t align, size_t n) {
  if (align % sizeof(void*) != 0 || (align & (align - 1)) != 0) return 22;  // EINVAL
  ++t_bench_model_allocs;
  void* p = __libc_memalign(align, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif  // RAPR_HEAP_TSAN

namespace rapr::cli {
namespace {

using namespace rapr::robot;
using rapr::control::Controller;
using rapr::control::ControllerConfig;
using rapr::control::ControllerOutput;
using rapr::control::ImpedanceOutput;
using rapr::control::Target;
using rapr::control::TorqueDistribution;
using Clock = std::chrono::steady_clock;

[[gnu::noinline]] void Escape(const void* p) { asm volatile("" : : "r"(p) : "memory"); }

// True when the interposed malloc above is the one in use (probe with a real allocation).
bool CanCountAllocations() {
  uint64_t before = t_bench_model_allocs;
  void* p = std::malloc(24);
  Escape(p);
  std::free(p);
  return t_bench_model_allocs == before + 1;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// One measured function: its batch means (ns per call) and the allocations it made.
struct Measured {
  const char* name;
  std::vector<double> batch_ns;
  uint64_t allocs = 0;
  uint64_t calls = 0;
};

int BenchModel(int scale) {
  const RobotDescription desc = LoadRobotOrExit(DefaultRobotPath());
  ControllerConfig cfg = ControllerConfig::FromDescription(desc);
  cfg.mode = rapr::control::ControlMode::kTask;
  Controller ctl(desc, cfg);
  const RobotKinematics kin(desc);
  const RobotDynamics dyn(desc);
  TorqueDistribution dist;
  dist.SetWeight(cfg.W);

  // 64 states near home: small tilts and shifts, a twist, the joint rates it implies.
  constexpr int kStates = 64;
  std::vector<Pose> poses(kStates);
  std::vector<Vector9d> qs(kStates), qds(kStates);
  std::vector<Vector6d> twists(kStates), us(kStates);
  std::vector<KinematicState> states(kStates);
  std::vector<DynamicsTerms> terms(kStates);
  for (int k = 0; k < kStates; ++k) {
    const double a = 2 * M_PI * k / kStates;
    Pose x = desc.home;
    x.p_WP_W += Vector3d(0.02 * std::cos(a), 0.02 * std::sin(3 * a), 0.01 * std::sin(a));
    x.R_WB = Eigen::AngleAxisd(0.3 * std::sin(2 * a), Vector3d(std::cos(a), std::sin(a), 0))
                 .toRotationMatrix() *
             Eigen::AngleAxisd(0.2 * std::cos(a), Vector3d::UnitZ()).toRotationMatrix() * x.R_WB;
    if (kin.InverseKinematics(x, &qs[k]) != IkStatus::kOk)
      throw Exit{kExitInternal, "bench model: a benchmark state has no IK solution"};
    poses[k] = x;
    kin.Evaluate(x, qs[k], &states[k]);
    twists[k] << 0.1 * std::sin(a), 0.05, -0.1 * std::cos(a), 0.5 * std::cos(2 * a), 0.3, -0.2;
    qds[k] = states[k].J * twists[k];
    Matrix96d Jdot;
    kin.JacobianDerivative(states[k], twists[k], &Jdot);
    dyn.Compute(states[k], twists[k], Jdot, cfg.dynamics, &terms[k]);
  }
  Target target;
  target.pose = desc.home;
  target.pose.p_WP_W.x() += 0.01;
  target.twist << 0.05, 0, 0, 0, 0.1, 0;
  rapr::control::ImpedanceGains gains = cfg.task_gains;
  for (int k = 0; k < kStates; ++k) {
    ImpedanceOutput imp;
    rapr::control::ComputeImpedance(poses[k], twists[k], target, gains, terms[k], &imp);
    us[k] = imp.u;
  }
  // Baseline inputs: SPD 6x6 matrices (the M of each state) and right-hand sides.
  std::vector<Matrix6d> spd(kStates);
  for (int k = 0; k < kStates; ++k) spd[k] = terms[k].M;

  // The tick factors J^T J with robot::Cholesky6 (the baseline stays Eigen::LLT).
  std::vector<rapr::robot::Cholesky6> jtj_chols(kStates);
  for (int k = 0; k < kStates; ++k) jtj_chols[k].Factor(states[k].JtJ);
  rapr::robot::Cholesky6 chol_kin;

  // Outputs kept alive so nothing is optimised away.
  Pose pose_out;
  KinematicState st_out;
  Vector6d tw_out;
  Vector9d jdot_t_out;
  Vector6d ct_out;
  DynamicsTerms dt_out;
  ImpedanceOutput imp_out;
  Vector9d tau_out;
  ControllerOutput ctl_out;
  Vector6d llt_out;
  Vector9d prod_out;
  uint32_t fault_flags = 0;

  enum { kKin, kDyn, kImp, kDist, kTick, kLlt, kProd, kCount };
  Measured m[kCount] = {{"kinematics: FK (2)-(3), J_l, K_l, J_p, J, J^T J, twist", {}},
                        {"dynamics: M, g, C t* (J_dot t*, C not formed)", {}},
                        {"impedance law (17), K~ (21)", {}},
                        {"torque distribution (18), J^T J factor reused", {}},
                        {"full tick: Controller::StepFromJoints", {}},
                        {"baseline: 6x6 LLT factor + solve", {}},
                        {"baseline: 9x6 matrix times 6-vector", {}}};

  auto run = [&](int which, int k) {
    switch (which) {
      case kKin:  // as the tick does it: FK and Jacobians in one pass, twist through J^T J's factor
        kin.EvaluateFromJoints(qs[k], &st_out);
        chol_kin.Factor(st_out.JtJ);
        tw_out = chol_kin.Solve(st_out.J.transpose() * qds[k]);
        break;
      case kDyn:  // as the tick: M, g, and C t* evaluated without forming J_dot or C
        dyn.ComputeInertiaGravity(states[k], cfg.dynamics, &dt_out);
        kin.JacobianDerivativeTimes(states[k], twists[k], target.twist, &jdot_t_out);
        ct_out = dyn.CoriolisTimes(states[k], twists[k], target.twist, jdot_t_out);
        break;
      case kImp:
        rapr::control::ComputeImpedance(poses[k], twists[k], target, gains, terms[k], &imp_out);
        break;
      case kDist:  // as the tick: the factor of J^T J comes from the twist estimate (W = I)
        dist.Distribute(states[k].J, jtj_chols[k], us[k], cfg.tau0_Nm, &tau_out);
        break;
      case kTick:
        ctl.StepFromJoints(qs[k], qds[k], target, &ctl_out);
        fault_flags |= ctl_out.flags & rapr::control::kFlagFault;
        break;
      case kLlt: {
        Eigen::LLT<Matrix6d> llt(spd[k]);
        llt_out = llt.solve(twists[k]);
        break;
      }
      case kProd:
        prod_out.noalias() = states[k].J * twists[k];
        break;
    }
  };

  const int batch = 200;
  const int batches = 100 * std::max(scale, 1);
  for (auto& x : m) x.batch_ns.reserve(batches);
  const bool counting = CanCountAllocations();
  // Warm-up (caches, branch predictors, lazy binding).
  for (int w = 0; w < kCount; ++w)
    for (int i = 0; i < 2 * batch; ++i) run(w, i % kStates);

  int idx = 0;
  for (int b = 0; b < batches; ++b) {
    for (int w = 0; w < kCount; ++w) {
      const uint64_t a0 = t_bench_model_allocs;
      const auto t0 = Clock::now();
      for (int i = 0; i < batch; ++i) run(w, (idx + i) % kStates);
      const auto t1 = Clock::now();
      m[w].allocs += t_bench_model_allocs - a0;
      m[w].calls += batch;
      m[w].batch_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
      Escape(&pose_out);
      Escape(&st_out);
      Escape(&tw_out);
      Escape(&jdot_t_out);
      Escape(&ct_out);
      Escape(&dt_out);
      Escape(&imp_out);
      Escape(&tau_out);
      Escape(&ctl_out);
      Escape(&llt_out);
      Escape(&prod_out);
    }
    idx = (idx + 7) % kStates;
  }

  double med[kCount];
  for (int w = 0; w < kCount; ++w) med[w] = Median(m[w].batch_ns);
  const double parts = med[kKin] + med[kDyn] + med[kImp] + med[kDist];
  const double tick_us = med[kTick] / 1000.0;

  std::printf("  robot file: %s\n", desc.source_file.c_str());
  std::printf("  %d ticks per figure (%d batches of %d, interleaved); median of batch means\n",
              batches * batch, batches, batch);
  std::printf("  %-50s %10s %8s %12s\n", "", "ns/call", "share", "allocs/call");
  for (int w = kKin; w <= kDist; ++w)
    std::printf("  %-50s %10.1f %7.1f%% %12.4f\n", m[w].name, med[w], 100.0 * med[w] / parts,
                counting ? static_cast<double>(m[w].allocs) / m[w].calls : -1.0);
  std::printf("  %-50s %10.1f %7.1f%%\n", "sum of the parts", parts, 100.0);
  std::printf("  %-50s %10.1f %7.1f%% %12.4f\n", m[kTick].name, med[kTick],
              100.0 * med[kTick] / parts,
              counting ? static_cast<double>(m[kTick].allocs) / m[kTick].calls : -1.0);
  std::printf("  %-50s %10.1f\n", m[kLlt].name, med[kLlt]);
  std::printf("  %-50s %10.1f\n", m[kProd].name, med[kProd]);
  std::printf("  %-50s %10.1fx\n", "tick / 6x6 LLT baseline",
              med[kTick] / std::max(med[kLlt], 1e-9));
  std::printf("  %-50s %10.1fx\n", "tick / 9x6 product baseline",
              med[kTick] / std::max(med[kProd], 1e-9));
  std::printf("  %-50s %10.3f us  (target <= 5 us: %s)\n", "tick cost", tick_us,
              tick_us <= 5.0 ? "met" : "NOT met");
  if (counting) {
    std::printf("  %-50s %10.4f  (%llu heap allocations in %llu ticks; target 0: %s)\n",
                "allocations per tick", static_cast<double>(m[kTick].allocs) / m[kTick].calls,
                static_cast<unsigned long long>(m[kTick].allocs),
                static_cast<unsigned long long>(m[kTick].calls),
                m[kTick].allocs == 0 ? "met" : "NOT met");
  } else {
    std::printf(
        "  %-50s %10s  (malloc is interposed elsewhere in rapr; tests/control counts them)\n",
        "allocations per tick", "n/a");
  }
  if (fault_flags) std::printf("  WARNING: the controller faulted on a benchmark state\n");
  uint64_t total_allocs = 0;
  for (auto& x : m) total_allocs += (&x == &m[kLlt] || &x == &m[kProd]) ? 0 : x.allocs;
  return (fault_flags == 0 && (!counting || total_allocs == 0)) ? kExitOk : kExitFailed;
}

BenchRegistrar bench_model("model",
                           "controller tick (kinematics + dynamics + impedance + distribution): "
                           "ns per tick, each part's share, allocations per tick, vs a 6x6 LLT "
                           "solve and a 9x6 product",
                           BenchModel);

}  // namespace
}  // namespace rapr::cli
