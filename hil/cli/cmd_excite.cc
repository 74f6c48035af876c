// `rapr excite`: an excitation scenario for `rapr fit dynamics`. The target is a finite Fourier
// series per DoF (Swevers et al.; hil/sim FourierSpec: periodic, at rest at both ends), its
// coefficients optimised for the condition number of the identification regressor (column-scaled,
// identifiable columns, whitened as the fit builds it) under the workspace criteria, the joint
// limits (WorkspaceAnalyzer::Check at every sample) and the torque limit (the nominal model's
// minimum-norm torques, with friction, within a fraction of joint_torque_limit_Nm).
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>

#include "hil/cli/command_registry.h"
#include "hil/fit/dynamics_fit.h"
#include "hil/sim/trajectory.h"
#include "plugin/robot/workspace.h"

namespace rapr::cli {
namespace {

struct ExciteArgs {
  std::string robot = DefaultRobotPath(), out, name = "excite", description, plant_robot;
  double base_frequency_hz = 0.2, torque_fraction = 0.6, max_translation_m = 0.05,
         max_rotation_rad = 0.4;
  double workspace_margin = 1.4;
  int harmonics = 5, cycles = 2, iterations = 600, samples_per_period = 120;
  unsigned seed = 1;
};

// Projects the coefficients of one DoF onto the rest constraints sum l a_l = 0, sum l^2 b_l = 0.
void Project(sim::FourierSpec* f) {
  const int L = static_cast<int>(f->sin.size());
  for (int c = 0; c < 6; ++c) {
    double wa = 0, na = 0, wb = 0, nb = 0;
    for (int l = 0; l < L; ++l) {
      const double k = l + 1;
      wa += k * f->sin[l][c];
      na += k * k;
      wb += k * k * f->cos[l][c];
      nb += k * k * k * k;
    }
    for (int l = 0; l < L; ++l) {
      const double k = l + 1;
      f->sin[l][c] -= wa / na * k;
      f->cos[l][c] -= wb / nb * k * k;
    }
  }
}

struct Evaluation {
  bool feasible = false;
  std::string why;
  double cond = INFINITY, peak_tau_Nm = 0;
};

class Objective {
 public:
  Objective(const robot::RobotDescription& d, const ExciteArgs& a)
      : d_(d), a_(a), reg_(d, 0.02), wa_(reg_.kinematics()), theta_(fit::DynamicsParametersOf(d)) {}

  Evaluation operator()(const sim::FourierSpec& f, std::vector<int>* kept_out = nullptr) const {
    Evaluation e;
    fit::ProcessedSamples s;
    const int n = a_.samples_per_period;
    const double T = 1.0 / f.base_frequency_hz;
    fit::RegressorRow Y;
    robot::KinematicState st;
    // The workspace at 4x the regressor's samples (the scenario reader checks 200 per period), on
    // the trajectory amplified by the margin factor: the paper's law tracks with cm errors, and the
    // platform must stay clear of the criteria's boundaries (singularities) while it does.
    sim::FourierSpec wide = f;
    for (auto* m : {&wide.sin, &wide.cos})
      for (auto& row : *m)
        for (double& v : row) v *= a_.workspace_margin;
    for (int k = 0; k < 4 * n; ++k) {
      control::Target tg;
      sim::SampleFourier(wide, d_.home, k * T / (4 * n), &tg);
      const robot::WorkspaceReport w = wa_.Check(tg.pose);
      if (!w.in_workspace) {
        e.why = "outside the workspace: " + w.reason;
        return e;
      }
    }
    for (int k = 0; k < n; ++k) {
      control::Target tg;
      sim::SampleFourier(f, d_.home, (k + 0.5) * T / n, &tg);
      robot::Vector9d q, qd, qdd;
      if (!reg_.EvaluateAtPose(tg.pose, tg.twist, tg.accel, &Y, &q, &qd, &qdd, &st)) {
        e.why = "no IK at a sample";
        return e;
      }
      const robot::Vector9d tau = st.J * (st.J.transpose() * st.J).ldlt().solve(Y * theta_);
      e.peak_tau_Nm = std::max(e.peak_tau_Nm, tau.cwiseAbs().maxCoeff());
      s.q.push_back(q);
      s.qd.push_back(qd);
      s.qdd.push_back(qdd);
      s.tau.push_back(tau);
    }
    if (e.peak_tau_Nm > a_.torque_fraction * d_.actuation.joint_torque_limit_Nm) {
      e.why = "torque limit";
      return e;
    }
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
    int used = 0;
    fit::BuildRows(reg_, {s}, &A, &b, &used);
    if (kept_.empty()) {
      // The identifiable set of the model (structural): from this first feasible trajectory.
      kept_ = fit::IdentifiableSubset(A, {}, 1e-6).kept;
    }
    Eigen::MatrixXd An(A.rows(), kept_.size());
    for (size_t c = 0; c < kept_.size(); ++c) {
      const double nrm = A.col(kept_[c]).norm();
      An.col(c) =
          nrm > 0 ? Eigen::VectorXd(A.col(kept_[c]) / nrm) : Eigen::VectorXd(A.col(kept_[c]));
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(An.transpose() * An);
    const Eigen::VectorXd ev = es.eigenvalues().cwiseMax(0).cwiseSqrt();
    e.cond = ev.minCoeff() > 0 ? ev.maxCoeff() / ev.minCoeff() : INFINITY;
    e.feasible = std::isfinite(e.cond);
    if (kept_out) *kept_out = kept_;
    return e;
  }

 private:
  const robot::RobotDescription& d_;
  const ExciteArgs& a_;
  fit::DynamicsRegressor reg_;
  robot::WorkspaceAnalyzer wa_;
  Eigen::VectorXd theta_;
  mutable std::vector<int> kept_;
};

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

// 12 digits: the rest constraints hold to ~1e-12 after printing (the scenario reader checks 1e-9).
std::string Coef(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

void RunExcite(const ExciteArgs& a, int* exit_code) {
  if (a.harmonics < 2 || a.cycles < 1 || a.iterations < 1 || !(a.base_frequency_hz > 0))
    throw Exit{
        kExitBadInput,
        "rapr excite: --harmonics >= 2, --cycles >= 1, --iterations >= 1, --base-frequency > 0"};
  robot::RobotDescription d;
  try {
    d = robot::LoadRobotDescription(a.robot);
  } catch (const robot::RobotFileError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  Objective obj(d, a);
  std::mt19937 rng(a.seed);
  std::normal_distribution<double> n01(0, 1);
  const int L = a.harmonics;
  auto scale = [&](int c, int l) {  // amplitude scale of DoF c, harmonic l (0-based): ~1/(l+1)
    return (c < 3 ? a.max_translation_m : a.max_rotation_rad) / (l + 1);
  };
  sim::FourierSpec best;
  best.base_frequency_hz = a.base_frequency_hz;
  best.sin.assign(L, {});
  best.cos.assign(L, {});
  Evaluation be;
  // Start: small random coefficients, shrunk until feasible.
  for (int attempt = 0; attempt < 200 && !be.feasible; ++attempt) {
    const double s = 0.3 * std::pow(0.85, attempt % 20);
    for (int l = 0; l < L; ++l)
      for (int c = 0; c < 6; ++c) {
        best.sin[l][c] = s * scale(c, l) * n01(rng);
        best.cos[l][c] = s * scale(c, l) * n01(rng);
      }
    Project(&best);
    be = obj(best);
  }
  if (!be.feasible)
    throw Exit{kExitFailed, "rapr excite: no feasible start found (" + be.why + ")"};
  const double cond0 = be.cond;
  // (1+1) evolution strategy with the 1/5 success rule.
  double sigma = 0.15;
  int accepted = 0;
  for (int it = 0; it < a.iterations; ++it) {
    sim::FourierSpec cand = best;
    for (int l = 0; l < L; ++l)
      for (int c = 0; c < 6; ++c) {
        cand.sin[l][c] += sigma * scale(c, l) * n01(rng);
        cand.cos[l][c] += sigma * scale(c, l) * n01(rng);
      }
    Project(&cand);
    const Evaluation e = obj(cand);
    if (e.feasible && e.cond < be.cond) {
      best = cand;
      be = e;
      ++accepted;
      sigma *= 1.5;
    } else {
      sigma *= std::pow(1.5, -0.25);
    }
    sigma = std::min(std::max(sigma, 1e-3), 1.0);
  }
  std::vector<int> kept;
  be = obj(best, &kept);
  const double T = a.cycles / a.base_frequency_hz;
  std::ostringstream y;
  y << "# Generated by `rapr excite --seed " << a.seed << " --base-frequency "
    << a.base_frequency_hz << " --harmonics " << L << " --cycles " << a.cycles << " --iterations "
    << a.iterations << " --workspace-margin " << a.workspace_margin
    << (a.plant_robot.empty() ? "" : " --plant-robot " + a.plant_robot) << "` from " << a.robot
    << ".\n# Finite Fourier series per DoF (periodic, at rest at both ends), optimised for the "
       "condition number\n# of the identification regressor ("
    << kept.size() << " identifiable columns, scaled): " << Num(cond0) << " at the start, "
    << Num(be.cond) << " optimised;\n# peak model torque " << Num(be.peak_tau_Nm) << " N m (limit "
    << Num(a.torque_fraction) << " x " << Num(d.actuation.joint_torque_limit_Nm)
    << " N m), every sample inside the workspace criteria.\n"
    << "name: " << a.name << "\ndescription: "
    << (a.description.empty()
            ? "Excitation for rapr fit dynamics (rapr excite, seed " + std::to_string(a.seed) + ")"
            : a.description)
    << "\n"
    << (a.plant_robot.empty() ? "" : "plant: {robot_file: " + a.plant_robot + "}\n")
    << "phases:\n  - name: settle\n    mode: task\n    duration_s: 0.5\n    trajectory:\n      - "
       "hold: 0.5\n"
    << "  - name: excite\n    mode: task\n    duration_s: " << Num(T)
    << "\n    trajectory:\n      - fourier:\n"
    << "          base_frequency_hz: " << Num(a.base_frequency_hz)
    << "\n          cycles: " << a.cycles << "\n";
  for (const char* part : {"sin", "cos"}) {
    y << "          " << part << ":   # m (x y z), rad (rx ry rz); one row per harmonic\n";
    const auto& m = std::string(part) == "sin" ? best.sin : best.cos;
    for (int l = 0; l < L; ++l) {
      y << "            - [";
      for (int c = 0; c < 6; ++c) y << (c ? ", " : "") << Coef(m[l][c]);
      y << "]\n";
    }
  }
  y << "  - name: rest\n    mode: task\n    duration_s: 0.5\n    trajectory:\n      - hold: 0.5\n"
    << "assertions:\n  fault_ticks: {max: 0}\n  closure_violation_max_m: {max: 1.0e-4}\n";
  if (a.out.empty()) {
    std::cout << y.str();
  } else {
    std::ofstream f(a.out);
    f << y.str();
    if (!f) throw Exit{kExitInternal, "cannot write " + a.out};
  }
  std::fprintf(
      stderr,
      "rapr excite: condition number %.4g (start %.4g; %d of %d steps accepted), %zu identifiable "
      "columns, peak torque %.3g N m, %.3g s%s%s\n",
      be.cond, cond0, accepted, a.iterations, kept.size(), be.peak_tau_Nm, T,
      a.out.empty() ? "" : ", wrote ", a.out.c_str());
  *exit_code = kExitOk;
}

CommandRegistrar reg_excite(76, [](CLI::App& app, int* exit_code) {
  auto a = std::make_shared<ExciteArgs>();
  auto* sub = app.add_subcommand("excite",
                                 "Write an excitation scenario (Fourier series per DoF optimised "
                                 "for the fit's condition number)");
  sub->add_option("--robot", a->robot, "Robot file (the nominal model)");
  sub->add_option("--out", a->out, "Scenario file to write (default: stdout)");
  sub->add_option("--name", a->name, "Scenario name");
  sub->add_option("--description", a->description, "Scenario description");
  sub->add_option("--plant-robot", a->plant_robot,
                  "Write plant: {robot_file: FILE} (a path relative to the scenario file), e.g. an "
                  "as-built robot");
  sub->add_option("--seed", a->seed, "Random seed of the optimisation");
  sub->add_option("--base-frequency", a->base_frequency_hz, "Fundamental, Hz")
      ->check(CLI::PositiveNumber);
  sub->add_option("--harmonics", a->harmonics, "Harmonics per DoF");
  sub->add_option("--cycles", a->cycles, "Periods in the scenario");
  sub->add_option("--iterations", a->iterations, "Optimisation steps");
  sub->add_option("--torque-fraction", a->torque_fraction,
                  "Model torque bound as a fraction of the limit")
      ->check(CLI::Range(0.05, 1.0));
  sub->add_option("--max-translation", a->max_translation_m, "Amplitude scale of x y z, m")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-rotation", a->max_rotation_rad, "Amplitude scale of rx ry rz, rad")
      ->check(CLI::PositiveNumber);
  sub->add_option("--workspace-margin", a->workspace_margin,
                  "The workspace criteria must hold on the trajectory amplified by this factor")
      ->check(CLI::Range(1.0, 3.0));
  sub->callback([a, exit_code]() { RunExcite(*a, exit_code); });
});

}  // namespace
}  // namespace rapr::cli
