#include "plugin/robot/robot_description.h"

#include <yaml-cpp/yaml.h>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace rapr::robot {

RobotFileError::RobotFileError(const std::string& file, const std::string& key, int line,
                               const std::string& what)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) +
                         (key.empty() ? std::string() : ": key '" + key + "'") + ": " + what),
      key_(key) {}

namespace {

/// Reads typed values out of a YAML mapping, naming the key path and line on every error, and
/// rejecting keys it was not asked for (typos must not pass silently).
class Reader {
 public:
  Reader(const YAML::Node& node, std::string file, std::string path)
      : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (!node_.IsMap()) Fail(path_, node_, "expected a mapping");
  }

  [[noreturn]] void Fail(const std::string& key, const YAML::Node& at,
                         const std::string& what) const {
    int line = at.IsDefined() ? at.Mark().line + 1 : node_.Mark().line + 1;
    throw RobotFileError(file_, key, line, what);
  }

  std::string Key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }

  YAML::Node Get(const std::string& k) {
    seen_.insert(k);
    YAML::Node n = node_[k];
    if (!n.IsDefined() || n.IsNull()) Fail(Key(k), node_, "missing");
    return n;
  }

  Reader Child(const std::string& k) { return Reader(Get(k), file_, Key(k)); }

  /// True when the (optional) key is present and not null; marks it as seen.
  bool Has(const std::string& k) {
    seen_.insert(k);
    YAML::Node n = node_[k];
    return n.IsDefined() && !n.IsNull();
  }

  double Number(const std::string& k) { return AsNumber(Get(k), Key(k)); }

  double Positive(const std::string& k) {
    double v = Number(k);
    if (!(v > 0)) Fail(Key(k), node_[k], "must be > 0 (got " + Fmt(v) + ")");
    return v;
  }
  double NonNegative(const std::string& k) {
    double v = Number(k);
    if (!(v >= 0)) Fail(Key(k), node_[k], "must be >= 0 (got " + Fmt(v) + ")");
    return v;
  }
  double Fraction(const std::string& k) {
    double v = Number(k);
    if (!(v >= 0 && v <= 1)) Fail(Key(k), node_[k], "must be in [0, 1] (got " + Fmt(v) + ")");
    return v;
  }
  int Sign(const std::string& k) {
    double v = Number(k);
    if (v != 1.0 && v != -1.0) Fail(Key(k), node_[k], "must be 1 or -1 (got " + Fmt(v) + ")");
    return static_cast<int>(v);
  }
  std::string String(const std::string& k) {
    YAML::Node n = Get(k);
    if (!n.IsScalar()) Fail(Key(k), n, "expected a string");
    return n.as<std::string>();
  }

  template <int N>
  Eigen::Matrix<double, N, 1> Vector(const std::string& k) {
    YAML::Node n = Get(k);
    return AsVector<N>(n, Key(k));
  }

  template <int N>
  Eigen::Matrix<double, N, 1> AsVector(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence() || n.size() != N)
      Fail(key, n,
           "expected a list of " + std::to_string(N) + " numbers" +
               (n.IsSequence() ? " (got " + std::to_string(n.size()) + ")" : ""));
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = AsNumber(n[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  template <int N>
  std::array<double, N> Array(const std::string& k) {
    auto v = Vector<N>(k);
    std::array<double, N> a;
    for (int i = 0; i < N; ++i) a[i] = v[i];
    return a;
  }
  template <int N>
  std::array<double, N> PositiveArray(const std::string& k) {
    auto a = Array<N>(k);
    for (int i = 0; i < N; ++i)
      if (!(a[i] > 0)) Fail(Key(k) + "[" + std::to_string(i) + "]", node_[k], "must be > 0");
    return a;
  }
  template <int N>
  std::array<double, N> FractionArray(const std::string& k) {
    auto a = Array<N>(k);
    for (int i = 0; i < N; ++i)
      if (!(a[i] >= 0 && a[i] <= 1))
        Fail(Key(k) + "[" + std::to_string(i) + "]", node_[k], "must be in [0, 1]");
    return a;
  }

  Vector3d UnitVector(const std::string& k) {
    Vector3d v = Vector<3>(k);
    if (std::abs(v.norm() - 1.0) > 1e-6)
      Fail(Key(k), node_[k], "not a unit vector (norm " + Fmt(v.norm()) + ")");
    return v.normalized();
  }

  Matrix3d SymmetricPositiveMatrix(const std::string& k) {
    YAML::Node n = Get(k);
    if (!n.IsSequence() || n.size() != 3) Fail(Key(k), n, "expected a 3x3 matrix (3 rows of 3)");
    Matrix3d m;
    for (int r = 0; r < 3; ++r)
      m.row(r) = AsVector<3>(n[r], Key(k) + "[" + std::to_string(r) + "]").transpose();
    if ((m - m.transpose()).norm() > 1e-12 * (1 + m.norm())) Fail(Key(k), n, "not symmetric");
    Eigen::SelfAdjointEigenSolver<Matrix3d> es(m);
    if (!(es.eigenvalues().minCoeff() > 0)) Fail(Key(k), n, "not positive definite");
    return m;
  }

  /// Every key of the mapping must have been read (or be listed as informational).
  void RejectUnknown(const std::set<std::string>& ignored = {}) const {
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) Fail(Key("?"), kv.first, "a key must be a name");  // `? [a]: 1`
      std::string k = kv.first.as<std::string>();
      if (!seen_.count(k) && !ignored.count(k)) Fail(Key(k), kv.first, "unknown key");
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& file() const { return file_; }

 private:
  static std::string Fmt(double v) {
    std::ostringstream os;
    os.precision(9);
    os << v;
    return os.str();
  }
  double AsNumber(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(key, n, "expected a number");
    double v;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(key, n, "expected a number, got '" + n.as<std::string>() + "'");
    }
    if (!std::isfinite(v)) Fail(key, n, "not a finite number");
    return v;
  }

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> seen_;
};

CrankJoint ReadJoint(Reader r) {
  CrankJoint j;
  j.name = r.String("name");
  j.pivot_W_m = r.Vector<3>("pivot_position_m");
  j.axis_W = r.UnitVector("axis_unit_vector_unitless");
  j.crank_at_zero_W_m = r.Vector<3>("crank_vector_at_zero_m");
  double len = j.crank_at_zero_W_m.norm();
  if (!(len > 0)) r.Fail(r.Key("crank_vector_at_zero_m"), r.node(), "crank length must be > 0");
  if (std::abs(j.crank_at_zero_W_m.dot(j.axis_W)) > 1e-6 * len)
    r.Fail(r.Key("crank_vector_at_zero_m"), r.node()["crank_vector_at_zero_m"],
           "not perpendicular to axis_unit_vector_unitless");
  j.ik_branch_sign = r.Sign("ik_branch_sign_unitless");
  auto lim = r.Array<2>("limits_rad");
  if (!(lim[0] < lim[1]) || lim[1] - lim[0] > 2 * M_PI + 1e-12)
    r.Fail(r.Key("limits_rad"), r.node()["limits_rad"],
           "must be [lower, upper] with lower < upper and a span of at most 2 pi");
  j.limit_lower_rad = lim[0];
  j.limit_upper_rad = lim[1];
  if (r.Has("friction")) {
    Reader f = r.Child("friction");
    if (f.Has("coulomb_Nm")) j.coulomb_friction_Nm = f.NonNegative("coulomb_Nm");
    if (f.Has("viscous_Nms_per_rad"))
      j.viscous_friction_Nms_per_rad = f.NonNegative("viscous_Nms_per_rad");
    f.RejectUnknown();
  }
  if (r.Has("encoder_zero_offset_rad")) {
    j.encoder_zero_offset_rad = r.Number("encoder_zero_offset_rad");
    if (!(std::abs(j.encoder_zero_offset_rad) <= M_PI))
      r.Fail(r.Key("encoder_zero_offset_rad"), r.node()["encoder_zero_offset_rad"],
             "must be within [-pi, pi] rad");
  }
  r.RejectUnknown();
  return j;
}

LegDescription ReadLeg(Reader r) {
  LegDescription leg;
  leg.name = r.String("name");
  YAML::Node joints = r.Get("actuated_joints");
  if (!joints.IsSequence() || joints.size() != 3)
    r.Fail(r.Key("actuated_joints"), joints, "expected a list of 3 joints (RU chain first)");
  for (int k = 0; k < 3; ++k)
    leg.joints[k] =
        ReadJoint(Reader(joints[k], r.file(), r.Key("actuated_joints[" + std::to_string(k) + "]")));
  leg.distal_link_length_m = r.Positive("distal_link_length_m");
  leg.rod_attachment_m = r.PositiveArray<2>("rod_attachment_distance_from_u_joint_m");
  leg.rod_length_m = r.PositiveArray<2>("rod_length_m");
  leg.fk_assembly_mode_sign = r.Sign("fk_assembly_mode_sign_unitless");
  leg.spherical_joint_neutral_axis_B = r.UnitVector("spherical_joint_neutral_axis_body_unitless");
  for (int j = 0; j < 2; ++j)
    if (!(leg.rod_attachment_m[j] < leg.distal_link_length_m))
      r.Fail(r.Key("rod_attachment_distance_from_u_joint_m"), r.node(),
             "rod attachment must lie on the distal link (< distal_link_length_m)");
  r.RejectUnknown();
  return leg;
}

RobotDescription Read(const YAML::Node& root, const std::string& file) {
  RobotDescription d;
  d.source_file = file;
  Reader top(root, file, "");

  {
    Reader env = top.Child("environment");
    d.gravity_W_mps2 = env.Vector<3>("gravity_vector_mps2");
    env.RejectUnknown();
  }
  {
    Reader pl = top.Child("platform");
    YAML::Node u = pl.Get("spherical_joint_centres_body_m");
    if (!u.IsSequence() || u.size() != 3)
      pl.Fail(pl.Key("spherical_joint_centres_body_m"), u, "expected 3 points");
    for (int i = 0; i < 3; ++i)
      d.platform.u_B_m[i] =
          pl.AsVector<3>(u[i], pl.Key("spherical_joint_centres_body_m[" + std::to_string(i) + "]"));
    if (((d.platform.u_B_m[1] - d.platform.u_B_m[0])
             .cross(d.platform.u_B_m[2] - d.platform.u_B_m[0]))
            .norm() < 1e-9)
      pl.Fail(pl.Key("spherical_joint_centres_body_m"), u, "the three points are collinear");
    d.platform.mass_kg = pl.Positive("mass_kg");
    d.platform.inertia_about_com_B_kgm2 = pl.SymmetricPositiveMatrix("inertia_about_com_body_kgm2");
    d.platform.spherical_joint_max_angle_deg = pl.Positive("spherical_joint_max_angle_deg");
    pl.RejectUnknown();
  }
  {
    Reader a = top.Child("actuation");
    auto& act = d.actuation;
    act.joint_side_inertia_kgm2 = a.Positive("joint_side_inertia_kgm2");
    act.joint_torque_limit_Nm = a.Positive("joint_torque_limit_Nm");
    act.rotor_inertia_kgm2 = a.Positive("rotor_inertia_kgm2");
    act.belt_ratio = a.Positive("belt_ratio_unitless");
    act.pulley_inertia_joint_side_kgm2 = a.NonNegative("pulley_inertia_joint_side_kgm2");
    act.motor_rated_torque_Nm = a.Positive("motor_rated_torque_Nm");
    act.motor_peak_torque_Nm = a.Positive("motor_peak_torque_Nm");
    act.joint_rated_torque_Nm = a.Positive("joint_rated_torque_Nm");
    act.joint_peak_torque_Nm = a.Positive("joint_peak_torque_Nm");
    if (act.motor_peak_torque_Nm < act.motor_rated_torque_Nm)
      a.Fail(a.Key("motor_peak_torque_Nm"), a.node(), "peak torque below rated torque");
    a.RejectUnknown();
  }
  {
    Reader f = top.Child("friction");
    d.friction.coulomb_Nm = f.NonNegative("coulomb_Nm");
    d.friction.viscous_Nms_per_rad = f.NonNegative("viscous_Nms_per_rad");
    f.RejectUnknown();
  }
  if (top.Has("payload")) {
    Reader p = top.Child("payload");
    auto& P = d.payload;
    P.present = true;
    P.mass_kg = p.Positive("mass_kg");
    P.com_B_m = p.Vector<3>("com_body_m");
    P.inertia_about_com_B_kgm2 = p.SymmetricPositiveMatrix("inertia_about_com_body_kgm2");
    Eigen::SelfAdjointEigenSolver<Matrix3d> es(P.inertia_about_com_B_kgm2);
    const Vector3d e = es.eigenvalues();
    const double tol = 1e-12 * e.sum();
    if (e[0] + e[1] < e[2] - tol)
      p.Fail(p.Key("inertia_about_com_body_kgm2"), p.node()["inertia_about_com_body_kgm2"],
             "not a physical inertia: principal moments violate the triangle inequality");
    p.RejectUnknown();
  }
  {
    Reader l = top.Child("links");
    auto& L = d.links;
    L.crank_mass_kg = l.PositiveArray<3>("crank_mass_kg");
    L.crank_com_fraction = l.FractionArray<3>("crank_com_fraction_unitless");
    L.crank_inertia_about_axis_kgm2 = l.PositiveArray<3>("crank_inertia_about_axis_kgm2");
    L.distal_link_mass_kg = l.Positive("distal_link_mass_kg");
    L.distal_link_inertia_perp_com_kgm2 = l.Positive("distal_link_inertia_perp_com_kgm2");
    L.distal_link_com_fraction_from_u_joint =
        l.Fraction("distal_link_com_fraction_from_u_joint_unitless");
    L.rod_mass_kg = l.PositiveArray<2>("rod_mass_kg");
    L.rod_com_fraction_from_crank = l.FractionArray<2>("rod_com_fraction_from_crank_unitless");
    L.rod_inertia_perp_com_kgm2 = l.PositiveArray<2>("rod_inertia_perp_com_kgm2");
    l.RejectUnknown();
  }
  {
    YAML::Node legs = top.Get("legs");
    if (!legs.IsSequence() || legs.size() != 3) top.Fail("legs", legs, "expected a list of 3 legs");
    for (int i = 0; i < 3; ++i)
      d.legs[i] = ReadLeg(Reader(legs[i], file, "legs[" + std::to_string(i) + "]"));
  }
  {
    Reader h = top.Child("home");
    Vector3d p = h.Vector<3>("position_m");
    Eigen::Vector4d q = h.Vector<4>("quaternion_wxyz_unitless");
    if (std::abs(q.norm() - 1.0) > 1e-6)
      h.Fail(h.Key("quaternion_wxyz_unitless"), h.node()["quaternion_wxyz_unitless"],
             "not a unit quaternion");
    d.home = Pose::FromQuaternion(p, q);
    h.RejectUnknown();
  }
  {
    Reader c = top.Child("control");
    d.gains.K_translational_N_per_m = c.NonNegative("K_translational_N_per_m");
    d.gains.K_rotational_Nm = c.NonNegative("K_rotational_Nm");
    d.gains.D_translational_Ns_per_m = c.NonNegative("D_translational_Ns_per_m");
    d.gains.D_rotational_Nms_per_rad = c.NonNegative("D_rotational_Nms_per_rad");
    c.RejectUnknown();
  }
  {
    Reader w = top.Child("workspace_criteria");
    auto& W = d.workspace;
    W.characteristic_length_m = w.Positive("characteristic_length_m");
    W.min_inverse_condition_JlJp_homogenized =
        w.NonNegative("min_inverse_condition_JlJp_homogenized_unitless");
    W.min_transmission_sine = w.NonNegative("min_transmission_sine_unitless");
    W.min_interleg_link_distance_m = w.NonNegative("min_interleg_link_distance_m");
    W.min_link_platform_distance_m = w.NonNegative("min_link_platform_distance_m");
    W.u_joint_max_lateral_deg = w.Positive("u_joint_max_lateral_deg");
    W.rod_spherical_joint_max_deg = w.Positive("rod_spherical_joint_max_deg");
    w.RejectUnknown();
  }
  // `design` holds the informational values the geometry was derived from; it is not used.
  top.RejectUnknown({"design"});
  return d;
}

}  // namespace

std::array<std::string, 9> JointNames(const RobotDescription& d) {
  std::array<std::string, 9> names;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) names[3 * i + k] = d.legs[i].joints[k].name;
  return names;
}

FrictionDescription JointFriction(const RobotDescription& d, int leg, int k) {
  const CrankJoint& j = d.legs[leg].joints[k];
  FrictionDescription f = d.friction;
  if (j.coulomb_friction_Nm) f.coulomb_Nm = *j.coulomb_friction_Nm;
  if (j.viscous_friction_Nms_per_rad) f.viscous_Nms_per_rad = *j.viscous_friction_Nms_per_rad;
  return f;
}

bool HasPerJointFriction(const RobotDescription& d) {
  for (const auto& leg : d.legs)
    for (const auto& j : leg.joints)
      if (j.coulomb_friction_Nm || j.viscous_friction_Nms_per_rad) return true;
  return false;
}

RobotDescription ParseRobotDescription(const std::string& yaml_text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw RobotFileError(name, "", e.mark.line + 1, "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw RobotFileError(name, "", 0, "expected a YAML mapping at the top level");
  return Read(root, name);
}

RobotDescription LoadRobotDescription(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw RobotFileError(path, "", 0, "cannot open the robot file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseRobotDescription(ss.str(), path);
}

namespace {
// The shortest of %.15g .. %.17g that reads back as the same double.
std::string N(double v) {
  if (v == 0.0) v = 0.0;
  char buf[40];
  for (int prec = 15; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
std::string V3(const Vector3d& v) {
  return "[" + N(v.x()) + ", " + N(v.y()) + ", " + N(v.z()) + "]";
}
template <size_t K>
std::string A(const std::array<double, K>& a) {
  std::string s = "[";
  for (size_t i = 0; i < K; ++i) s += (i ? ", " : "") + N(a[i]);
  return s + "]";
}
std::string M3(const Matrix3d& m) {
  return "[" + V3(m.row(0).transpose()) + ", " + V3(m.row(1).transpose()) + ", " +
         V3(m.row(2).transpose()) + "]";
}
}  // namespace

std::string WriteRobotDescription(const RobotDescription& d, const std::string& header) {
  std::ostringstream o;
  std::istringstream hs(header);
  for (std::string line; std::getline(hs, line);) o << "# " << line << "\n";
  o << "environment:\n  gravity_vector_mps2: " << V3(d.gravity_W_mps2) << "\n\n";
  const auto& P = d.platform;
  o << "platform:\n  spherical_joint_centres_body_m: [" << V3(P.u_B_m[0]) << ", " << V3(P.u_B_m[1])
    << ", " << V3(P.u_B_m[2]) << "]\n  mass_kg: " << N(P.mass_kg)
    << "\n  inertia_about_com_body_kgm2: " << M3(P.inertia_about_com_B_kgm2)
    << "\n  spherical_joint_max_angle_deg: " << N(P.spherical_joint_max_angle_deg) << "\n\n";
  const auto& a = d.actuation;
  o << "actuation:\n  joint_side_inertia_kgm2: " << N(a.joint_side_inertia_kgm2)
    << "\n  joint_torque_limit_Nm: " << N(a.joint_torque_limit_Nm)
    << "\n  rotor_inertia_kgm2: " << N(a.rotor_inertia_kgm2)
    << "\n  belt_ratio_unitless: " << N(a.belt_ratio)
    << "\n  pulley_inertia_joint_side_kgm2: " << N(a.pulley_inertia_joint_side_kgm2)
    << "\n  motor_rated_torque_Nm: " << N(a.motor_rated_torque_Nm)
    << "\n  motor_peak_torque_Nm: " << N(a.motor_peak_torque_Nm)
    << "\n  joint_rated_torque_Nm: " << N(a.joint_rated_torque_Nm)
    << "\n  joint_peak_torque_Nm: " << N(a.joint_peak_torque_Nm) << "\n\n";
  o << "friction:\n  coulomb_Nm: " << N(d.friction.coulomb_Nm)
    << "\n  viscous_Nms_per_rad: " << N(d.friction.viscous_Nms_per_rad) << "\n\n";
  if (d.payload.present)
    o << "payload:\n  mass_kg: " << N(d.payload.mass_kg)
      << "\n  com_body_m: " << V3(d.payload.com_B_m)
      << "\n  inertia_about_com_body_kgm2: " << M3(d.payload.inertia_about_com_B_kgm2) << "\n\n";
  const auto& L = d.links;
  o << "links:\n  crank_mass_kg: " << A(L.crank_mass_kg)
    << "\n  crank_com_fraction_unitless: " << A(L.crank_com_fraction)
    << "\n  crank_inertia_about_axis_kgm2: " << A(L.crank_inertia_about_axis_kgm2)
    << "\n  distal_link_mass_kg: " << N(L.distal_link_mass_kg)
    << "\n  distal_link_inertia_perp_com_kgm2: " << N(L.distal_link_inertia_perp_com_kgm2)
    << "\n  distal_link_com_fraction_from_u_joint_unitless: "
    << N(L.distal_link_com_fraction_from_u_joint) << "\n  rod_mass_kg: " << A(L.rod_mass_kg)
    << "\n  rod_com_fraction_from_crank_unitless: " << A(L.rod_com_fraction_from_crank)
    << "\n  rod_inertia_perp_com_kgm2: " << A(L.rod_inertia_perp_com_kgm2) << "\n\nlegs:\n";
  for (const auto& leg : d.legs) {
    o << "  - name: " << leg.name << "\n    actuated_joints:\n";
    for (const auto& j : leg.joints) {
      o << "      - name: " << j.name << "\n        pivot_position_m: " << V3(j.pivot_W_m)
        << "\n        axis_unit_vector_unitless: " << V3(j.axis_W)
        << "\n        crank_vector_at_zero_m: " << V3(j.crank_at_zero_W_m)
        << "\n        ik_branch_sign_unitless: " << j.ik_branch_sign << "\n        limits_rad: ["
        << N(j.limit_lower_rad) << ", " << N(j.limit_upper_rad) << "]\n";
      if (j.coulomb_friction_Nm || j.viscous_friction_Nms_per_rad) {
        o << "        friction: {";
        if (j.coulomb_friction_Nm) o << "coulomb_Nm: " << N(*j.coulomb_friction_Nm);
        if (j.coulomb_friction_Nm && j.viscous_friction_Nms_per_rad) o << ", ";
        if (j.viscous_friction_Nms_per_rad)
          o << "viscous_Nms_per_rad: " << N(*j.viscous_friction_Nms_per_rad);
        o << "}\n";
      }
      if (j.encoder_zero_offset_rad != 0)
        o << "        encoder_zero_offset_rad: " << N(j.encoder_zero_offset_rad) << "\n";
    }
    o << "    distal_link_length_m: " << N(leg.distal_link_length_m)
      << "\n    rod_attachment_distance_from_u_joint_m: " << A(leg.rod_attachment_m)
      << "\n    rod_length_m: " << A(leg.rod_length_m)
      << "\n    fk_assembly_mode_sign_unitless: " << leg.fk_assembly_mode_sign
      << "\n    spherical_joint_neutral_axis_body_unitless: "
      << V3(leg.spherical_joint_neutral_axis_B) << "\n";
  }
  const Eigen::Vector4d q = d.home.quaternion_wxyz();
  o << "\nhome:\n  position_m: " << V3(d.home.p_WP_W) << "\n  quaternion_wxyz_unitless: ["
    << N(q[0]) << ", " << N(q[1]) << ", " << N(q[2]) << ", " << N(q[3]) << "]\n\n";
  const auto& g = d.gains;
  o << "control:\n  K_translational_N_per_m: " << N(g.K_translational_N_per_m)
    << "\n  K_rotational_Nm: " << N(g.K_rotational_Nm)
    << "\n  D_translational_Ns_per_m: " << N(g.D_translational_Ns_per_m)
    << "\n  D_rotational_Nms_per_rad: " << N(g.D_rotational_Nms_per_rad) << "\n\n";
  const auto& w = d.workspace;
  o << "workspace_criteria:\n  characteristic_length_m: " << N(w.characteristic_length_m)
    << "\n  min_inverse_condition_JlJp_homogenized_unitless: "
    << N(w.min_inverse_condition_JlJp_homogenized)
    << "\n  min_transmission_sine_unitless: " << N(w.min_transmission_sine)
    << "\n  min_interleg_link_distance_m: " << N(w.min_interleg_link_distance_m)
    << "\n  min_link_platform_distance_m: " << N(w.min_link_platform_distance_m)
    << "\n  u_joint_max_lateral_deg: " << N(w.u_joint_max_lateral_deg)
    << "\n  rod_spherical_joint_max_deg: " << N(w.rod_spherical_joint_max_deg) << "\n";
  return o.str();
}

}  // namespace rapr::robot
