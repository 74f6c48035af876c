#include "hil/fit/dynamics_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace rapr::fit {

using robot::Vector9d;

namespace {

std::string Line(size_t row) { return std::to_string(row + 2); }  // header is line 1

struct Biquad {
  double b0, b1, b2, a1, a2;
};

std::vector<double> RunBiquad(const Biquad& f, const std::vector<double>& x) {
  std::vector<double> y(x.size());
  const double u = x.empty() ? 0 : x[0];
  double z2 = (f.b2 - f.a2) * u, z1 = (f.b1 - f.a1) * u + z2;  // steady state at x[0]
  for (size_t n = 0; n < x.size(); ++n) {
    const double yn = f.b0 * x[n] + z1;
    z1 = f.b1 * x[n] - f.a1 * yn + z2;
    z2 = f.b2 * x[n] - f.a2 * yn;
    y[n] = yn;
  }
  return y;
}

}  // namespace

std::vector<double> FiltFilt(const std::vector<double>& x, double cutoff_hz, double period_s) {
  const double K = std::tan(M_PI * cutoff_hz * period_s);
  Biquad s[2];
  const double Q[2] = {0.54119610014619701, 1.3065629648763766};  // 4th-order Butterworth poles
  for (int i = 0; i < 2; ++i) {
    const double norm = 1 + K / Q[i] + K * K;
    s[i].b0 = K * K / norm;
    s[i].b1 = 2 * s[i].b0;
    s[i].b2 = s[i].b0;
    s[i].a1 = 2 * (K * K - 1) / norm;
    s[i].a2 = (1 - K / Q[i] + K * K) / norm;
  }
  const size_t n = x.size();
  const size_t pad = std::min(n - 1, static_cast<size_t>(std::ceil(3.0 / (cutoff_hz * period_s))));
  std::vector<double> ext;
  ext.reserve(n + 2 * pad);
  for (size_t k = pad; k >= 1; --k) ext.push_back(2 * x[0] - x[k]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (size_t k = 1; k <= pad; ++k) ext.push_back(2 * x[n - 1] - x[n - 1 - k]);
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& f : s) ext = RunBiquad(f, ext);
    std::reverse(ext.begin(), ext.end());
  }
  return std::vector<double>(ext.begin() + pad, ext.begin() + pad + n);
}

JointSamples SamplesFromColumns(const ColumnSource& log, const std::array<std::string, 9>& joints) {
  JointSamples s;
  s.source = log.path;
  auto find = [&](const std::string& name) -> const std::vector<double>& {
    for (size_t i = 0; i < log.names->size(); ++i)
      if ((*log.names)[i] == name) return (*log.columns)[i];
    throw FitInputError(log.path + ": no column '" + name +
                        "' (the fit needs time_s, q_meas_<joint>_rad "
                        "and tau_applied_<joint>_Nm)");
  };
  const auto& t = find("time_s");
  std::array<const std::vector<double>*, 9> q{}, tau{};
  std::array<std::string, 9> qn, tn;
  for (int k = 0; k < 9; ++k) {
    qn[k] = "q_meas_" + joints[k] + "_rad";
    tn[k] = "tau_applied_" + joints[k] + "_Nm";
    q[k] = &find(qn[k]);
    tau[k] = &find(tn[k]);
  }
  const size_t n = t.size();
  for (size_t r = 0; r < n; ++r) {
    if (!std::isfinite(t[r]))
      throw FitInputError(log.path + ":" + Line(r) + ": column 'time_s': not a finite number");
    for (int k = 0; k < 9; ++k) {
      if (!std::isfinite((*q[k])[r]))
        throw FitInputError(log.path + ":" + Line(r) + ": column '" + qn[k] +
                            "': not a finite number");
      if (!std::isfinite((*tau[k])[r]))
        throw FitInputError(log.path + ":" + Line(r) + ": column '" + tn[k] +
                            "': not a finite number");
    }
  }
  if (n >= 2) {
    const double h = (t[n - 1] - t[0]) / (n - 1);
    for (size_t r = 1; r < n; ++r) {
      const double dt = t[r] - t[r - 1];
      if (!(dt > 0) || std::abs(dt - h) > 0.01 * h)
        throw FitInputError(log.path + ":" + Line(r) +
                            ": column 'time_s': not uniformly sampled (step " + std::to_string(dt) +
                            " s, mean " + std::to_string(h) + " s)");
    }
  }
  s.time_s = t;
  s.q_rad.resize(n);
  s.tau_Nm.resize(n);
  for (size_t r = 0; r < n; ++r)
    for (int k = 0; k < 9; ++k) {
      s.q_rad[r][k] = (*q[k])[r];
      s.tau_Nm[r][k] = (*tau[k])[r];
    }
  return s;
}

ProcessedSamples Preprocess(const JointSamples& in, const PreprocessOptions& o) {
  const size_t n = in.time_s.size();
  const double duration = n >= 2 ? in.time_s.back() - in.time_s.front() : 0;
  if (n < 16 || duration - 2 * o.trim_s < o.min_duration_s)
    throw FitInputError(in.source + ": too short: " + std::to_string(n) + " rows (" +
                        std::to_string(duration) + " s); the fit needs at least " +
                        std::to_string(o.min_duration_s + 2 * o.trim_s) + " s of log");
  ProcessedSamples out;
  out.source = in.source;
  const double h = duration / (n - 1);
  out.period_s = h;
  if (!(o.cutoff_hz > 0 && o.cutoff_hz < 0.45 / h) ||
      !(o.tau_cutoff_hz >= 0 && o.tau_cutoff_hz < 0.45 / h))
    throw FitInputError(in.source + ": the filter cut-off must be within (0, 0.45 / period)");
  std::vector<std::vector<double>> qf(9), tf(9);
  std::vector<double> col(n);
  for (int k = 0; k < 9; ++k) {
    for (size_t r = 0; r < n; ++r) col[r] = in.q_rad[r][k];
    qf[k] = FiltFilt(col, o.cutoff_hz, h);
    for (size_t r = 0; r < n; ++r) col[r] = in.tau_Nm[r][k];
    tf[k] = o.tau_cutoff_hz > 0 ? FiltFilt(col, o.tau_cutoff_hz, h) : col;
  }
  const size_t trim = std::max<size_t>(1, static_cast<size_t>(std::lround(o.trim_s / h)));
  const size_t step = std::max(1, o.decimate);
  // Five-point central differences (error O(h^4)) of the filtered angles.
  for (size_t r = std::max<size_t>(trim, 2); r + std::max<size_t>(trim, 2) < n; r += step) {
    Vector9d q, qd, qdd, tau;
    for (int k = 0; k < 9; ++k) {
      const auto& x = qf[k];
      q[k] = x[r];
      qd[k] = (-x[r + 2] + 8 * x[r + 1] - 8 * x[r - 1] + x[r - 2]) / (12 * h);
      qdd[k] = (-x[r + 2] + 16 * x[r + 1] - 30 * x[r] + 16 * x[r - 1] - x[r - 2]) / (12 * h * h);
      tau[k] = tf[k][r];
    }
    out.time_s.push_back(in.time_s[r]);
    out.q.push_back(q);
    out.qd.push_back(qd);
    out.qdd.push_back(qdd);
    out.tau.push_back(tau);
  }
  return out;
}

void BuildRows(const DynamicsRegressor& reg, const std::vector<ProcessedSamples>& data,
               Eigen::MatrixXd* A, Eigen::VectorXd* b, int* samples) {
  size_t total = 0;
  for (const auto& d : data) total += d.q.size();
  A->resize(6 * total, kNumDynamicsParameters);
  b->resize(6 * total);
  RegressorRow Y;
  robot::KinematicState st;
  int n = 0;
  for (const auto& d : data)
    for (size_t r = 0; r < d.q.size(); ++r) {
      if (!reg.Evaluate(d.q[r], d.qd[r], d.qdd[r], &Y, &st)) continue;
      // Whitening: W^T W = (J^T J)^-1, so |W r|^2 is the squared minimum-norm joint torque of r.
      const robot::Matrix6d JtJ = st.J.transpose() * st.J;
      Eigen::LLT<robot::Matrix6d> llt(JtJ);
      if (llt.info() != Eigen::Success) continue;
      // (J^T J)^-1 = L^-T L^-1 -> W = L^-1.
      const robot::Matrix6d W = llt.matrixL().solve(robot::Matrix6d::Identity());
      A->middleRows<6>(6 * n) = W * Y;
      b->segment<6>(6 * n) = W * (st.J.transpose() * d.tau[r]);
      ++n;
    }
  A->conservativeResize(6 * n, kNumDynamicsParameters);
  b->conservativeResize(6 * n);
  *samples = n;
}

double TorqueRms(const DynamicsRegressor& reg, const std::vector<ProcessedSamples>& data,
                 const Eigen::VectorXd& theta) {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  int n = 0;
  BuildRows(reg, data, &A, &b, &n);
  if (n == 0) return std::nan("");
  // |W r|^2 summed over the 6 rows of a sample is the squared minimum-norm 9-joint torque.
  return std::sqrt((A * theta - b).squaredNorm() / (9.0 * n));
}

DynamicsFit FitDynamics(const robot::RobotDescription& nominal,
                        const std::vector<ProcessedSamples>& data, const DynamicsFitOptions& o) {
  DynamicsRegressor reg(nominal, o.smooth_sign_velocity_rad_per_s);
  DynamicsFit out;
  out.names = DynamicsParameterNames(nominal);
  out.nominal = DynamicsParametersOf(nominal);
  for (const auto& d : data) out.sources.push_back(d.source);
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  BuildRows(reg, data, &A, &b, &out.samples);
  std::string srcs;
  for (const auto& s : out.sources) srcs += (srcs.empty() ? "" : ", ") + s;
  {
    double range = 0;
    for (const auto& d : data)
      for (int k = 0; k < 9; ++k) {
        double lo = INFINITY, hi = -INFINITY;
        for (const auto& q : d.q) lo = std::min(lo, q[k]), hi = std::max(hi, q[k]);
        if (!d.q.empty()) range = std::max(range, hi - lo);
      }
    if (range < 1e-3)
      throw FitInputError(srcs + ": unexciting trajectory: the joints do not move (largest range " +
                          std::to_string(range) + " rad)");
  }
  if (out.samples < 2 * kNumDynamicsParameters)
    throw FitInputError(srcs + ": too short: " + std::to_string(out.samples) +
                        " usable samples after filtering and decimation (need " +
                        std::to_string(2 * kNumDynamicsParameters) + ")");
  // Priority: the platform, the joint side and friction first; the bars' zeroth moments last (they
  // are exact combinations of the cranks' terms, see dynamics_regressor.h).
  std::vector<int> priority;
  for (int k = 0; k <= kJointSideInertia; ++k) priority.push_back(k);
  for (int k = kCoulomb; k < kTorqueOffset; ++k) priority.push_back(k);
  if (o.fit_torque_offsets)
    for (int k = kTorqueOffset; k < kNumDynamicsParameters; ++k) priority.push_back(k);
  for (int k = kCrankInertia; k < kDistalM0; ++k) priority.push_back(k);
  priority.push_back(kDistalM0 + 1);
  priority.push_back(kDistalM0 + 2);
  for (int j = 0; j < 2; ++j) {
    priority.push_back(kRodM0 + 3 * j + 1);
    priority.push_back(kRodM0 + 3 * j + 2);
  }
  priority.push_back(kDistalM0);
  priority.push_back(kRodM0);
  priority.push_back(kRodM0 + 3);
  Eigen::MatrixXd Ause = A;
  if (!o.fit_torque_offsets) Ause.middleCols<9>(kTorqueOffset).setZero();
  // A column whose effect at a typical value of its parameter is below 1e-7 of the torques is
  // invisible in these logs (numerical noise would otherwise pass for excitation).
  {
    const double m = std::max(out.nominal[kPlatformMass], 1e-3);
    Eigen::VectorXd typical = out.nominal.cwiseAbs();
    for (int c = 0; c < 3; ++c) typical[kPlatformFirstMoment + c] = 0.01 * m;
    for (int c = 3; c < 6; ++c)
      typical[kPlatformInertia + c] = 0.1 * typical.segment<3>(kPlatformInertia).maxCoeff();
    for (int k = 0; k < 9; ++k) {
      typical[kCoulomb + k] = std::max(typical[kCoulomb + k], 0.01);
      typical[kViscous + k] = std::max(typical[kViscous + k], 0.005);
      typical[kTorqueOffset + k] = 0.01;
    }
    const double bn = std::max(b.norm(), 1e-300);
    for (int k = 0; k < kNumDynamicsParameters; ++k)
      if (typical[k] * Ause.col(k).norm() < 1e-7 * bn) Ause.col(k).setZero();
  }
  out.identifiability = IdentifiableSubset(Ause, priority, o.identifiability_tolerance);
  // Unexciting: a platform, joint-side or friction parameter that the log cannot see.
  std::string blind;
  for (int k : out.identifiability.dropped)
    if (k <= kJointSideInertia || (k >= kCoulomb && k < kTorqueOffset) ||
        (o.fit_torque_offsets && k >= kTorqueOffset))
      blind += (blind.empty() ? "" : ", ") + out.names[k];
  if (!blind.empty())
    throw FitInputError(srcs + ": unexciting trajectory: the log does not determine " + blind +
                        " (rank " + std::to_string(out.identifiability.rank) +
                        " of the regressor's " + std::to_string(kNumDynamicsParameters) +
                        " columns)");
  if (out.identifiability.condition_number > o.max_condition_number) {
    // Name the parameters of the weakest direction (smallest singular vector, column-scaled).
    const auto& kept = out.identifiability.kept;
    Eigen::MatrixXd An(Ause.rows(), kept.size());
    for (size_t c = 0; c < kept.size(); ++c) An.col(c) = Ause.col(kept[c]).normalized();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(An.transpose() * An);
    const Eigen::VectorXd v = es.eigenvectors().col(0);
    std::vector<int> order(kept.size());
    for (size_t c = 0; c < kept.size(); ++c) order[c] = static_cast<int>(c);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return std::abs(v[a]) > std::abs(v[b]); });
    std::string weak;
    for (size_t c = 0; c < std::min<size_t>(4, order.size()); ++c)
      weak += (c ? ", " : "") + out.names[kept[order[c]]];
    throw FitInputError(srcs + ": unexciting trajectory: condition number of the regressor " +
                        std::to_string(out.identifiability.condition_number) + " > " +
                        std::to_string(o.max_condition_number) + "; weakest direction: " + weak);
  }
  std::vector<ParameterSpec> specs(kNumDynamicsParameters);
  std::vector<bool> kept(kNumDynamicsParameters, false);
  for (int k : out.identifiability.kept) kept[k] = true;
  for (int k = 0; k < kNumDynamicsParameters; ++k) {
    specs[k].name = out.names[k];
    specs[k].initial = out.nominal[k];
    specs[k].fixed = !kept[k];
  }
  // Bounds where the physics gives one: masses, inertias on the diagonal, friction >= 0.
  auto nonneg = [&](int k) {
    specs[k].lower = 0;
    specs[k].initial = std::max(0.0, specs[k].initial);
  };
  nonneg(kPlatformMass);
  for (int c = 0; c < 3; ++c) nonneg(kPlatformInertia + c);
  nonneg(kJointSideInertia);
  for (int k = 0; k < 9; ++k) {
    nonneg(kCoulomb + k);
    nonneg(kViscous + k);
  }
  out.result = FitLinear(A, b, specs, o.solver);
  out.fitted = out.result.x;
  out.sigma = out.result.sigma;
  out.torque_rms_Nm = std::sqrt((A * out.fitted - b).squaredNorm() / (9.0 * out.samples));
  out.torque_rms_nominal_Nm = std::sqrt((A * out.nominal - b).squaredNorm() / (9.0 * out.samples));
  return out;
}

}  // namespace rapr::fit
