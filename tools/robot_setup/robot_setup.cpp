// The analysis of softwalk-robot-setup: structure, frames, half-sitting, servos, inertia.
#include "robot_setup.hpp"

#include "softwalk/kinematics.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace softwalk::setup {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kGravity = 9.81;

// Points of the foot's geometry within this height of its lowest point make the contact
// rectangle (a box's bottom face, a sphere's bottom point, a cylinder's bottom circle).
constexpr double kContactTolerance_m = 1e-3;

std::string fmt(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Name tokens: split at non-alphanumerics and at lower->upper case changes ("LeftFootFT"
/// -> left, foot, ft), so that "ft" matches l_ankle_ft but not "left".
std::vector<std::string> tokens(const std::string& name) {
  std::vector<std::string> out;
  std::string cur;
  for (size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) {
      if (!cur.empty()) out.push_back(lower(cur));
      cur.clear();
      continue;
    }
    if (!cur.empty() && std::isupper(c) &&
        std::islower(static_cast<unsigned char>(cur.back())))
    {
      out.push_back(lower(cur));
      cur.clear();
    }
    cur += static_cast<char>(c);
  }
  if (!cur.empty()) out.push_back(lower(cur));
  return out;
}

bool looksLikeFtSensor(const std::string& name) {
  const std::string l = lower(name);
  if (l.find("force_sensor") != std::string::npos || l.find("forcesensor") != std::string::npos ||
      l.find("force_torque") != std::string::npos || l.find("forcetorque") != std::string::npos)
    return true;
  for (const auto& t : tokens(name))
    if (t == "ft" || t == "fts" || t == "ftsensor") return true;
  return false;
}

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return T;
}

/// URDF roll-pitch-yaw of a rotation (R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Vector3d rpyOf(const Eigen::Matrix3d& R) {
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  double roll, yaw;
  if (std::abs(std::cos(pitch)) > 1e-9) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return Eigen::Vector3d(roll, pitch, yaw);
}

// log(R) as a rotation vector (the rotation that takes identity to R), exact up to pi.
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return (2.0 * std::atan2(s, q.w()) / s) * q.vec();
}

std::string readFile(const std::string& path, const std::string& what) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw SetupError(path + ": cannot open " + what);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string directoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

bool fileExists(const std::string& path) {
  std::ifstream f(path);
  return static_cast<bool>(f);
}

// ---- meshes ----------------------------------------------------------------------------

/// The file a URDF mesh reference names, if it can be found: absolute, file://, relative
/// to the URDF's folder, or package://PKG/REST looked for as REST under the URDF's folder
/// and its parents (a description package's usual layout).
std::string resolveMesh(const std::string& filename, const std::string& urdf_dir) {
  std::string f = filename;
  if (f.rfind("file://", 0) == 0) f = f.substr(7);
  if (f.rfind("package://", 0) == 0) {
    const std::string rest = f.substr(10);
    const auto slash = rest.find('/');
    const std::string tail = slash == std::string::npos ? rest : rest.substr(slash + 1);
    std::string dir = urdf_dir;
    for (int up = 0; up < 4; ++up) {
      for (const std::string& cand : {dir + "/" + tail, dir + "/" + rest})
        if (fileExists(cand)) return cand;
      dir += "/..";
    }
    return "";
  }
  if (!f.empty() && f[0] != '/') f = urdf_dir + "/" + f;
  return fileExists(f) ? f : "";
}

/// Vertices of an STL file (binary or ASCII), empty if it is not one.
std::vector<Eigen::Vector3d> loadStlVertices(const std::string& path) {
  std::vector<Eigen::Vector3d> v;
  std::ifstream f(path, std::ios::binary);
  if (!f) return v;
  const std::string data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50ull * n == data.size()) {
      for (std::uint32_t t = 0; t < n; ++t)
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, data.data() + 84 + 50ull * t + 12 + 12ull * static_cast<unsigned>(k), 12);
          v.emplace_back(xyz[0], xyz[1], xyz[2]);
        }
      return v;
    }
  }
  if (data.rfind("solid", 0) == 0) {
    std::istringstream s(data);
    std::string word;
    while (s >> word)
      if (word == "vertex") {
        double x, y, z;
        if (s >> x >> y >> z) v.emplace_back(x, y, z);
      }
  }
  return v;
}

/// Points bounding a geometry in its own frame: box corners, sphere extremes, cylinder rim
/// samples, mesh vertices. `mesh_skipped` gets the reference of a mesh that could not be read.
std::vector<Eigen::Vector3d> geometryPoints(const urdf::Geometry& g, const std::string& urdf_dir,
                                            std::string* mesh_skipped, bool sphere_full) {
  std::vector<Eigen::Vector3d> pts;
  switch (g.type) {
    case urdf::Geometry::SPHERE: {
      const double r = static_cast<const urdf::Sphere&>(g).radius;
      if (sphere_full) {
        for (int a = 0; a < 3; ++a)
          for (double s : {-1.0, 1.0}) pts.push_back(s * r * Eigen::Vector3d::Unit(a));
      } else {
        pts.emplace_back(0.0, 0.0, 0.0);  // its centre; the caller adds the bottom point
      }
      break;
    }
    case urdf::Geometry::BOX: {
      const auto& d = static_cast<const urdf::Box&>(g).dim;
      for (double sx : {-0.5, 0.5})
        for (double sy : {-0.5, 0.5})
          for (double sz : {-0.5, 0.5}) pts.emplace_back(sx * d.x, sy * d.y, sz * d.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      constexpr int kRim = 72;
      for (double sz : {-0.5, 0.5})
        for (int i = 0; i < kRim; ++i) {
          const double a = 2.0 * kPi * i / kRim;
          pts.emplace_back(c.radius * std::cos(a), c.radius * std::sin(a), sz * c.length);
        }
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(g);
      const std::string file = resolveMesh(m.filename, urdf_dir);
      std::vector<Eigen::Vector3d> v;
      if (!file.empty()) v = loadStlVertices(file);
      if (v.empty()) {
        if (mesh_skipped) *mesh_skipped = m.filename;
        break;
      }
      for (auto& p : v) pts.push_back(Eigen::Vector3d(p.x() * m.scale.x, p.y() * m.scale.y, p.z() * m.scale.z));
      break;
    }
    default:
      break;
  }
  return pts;
}

// ---- tree helpers on the kinematic model -------------------------------------------------

struct Tree {
  const KinematicModel& m;
  std::vector<std::vector<int>> children;
  std::vector<int> depth;

  explicit Tree(const KinematicModel& model) : m(model) {
    children.resize(static_cast<size_t>(m.numFrames()));
    depth.assign(static_cast<size_t>(m.numFrames()), 0);
    for (int f = 1; f < m.numFrames(); ++f) {
      children[static_cast<size_t>(m.frameParent(f))].push_back(f);
      depth[static_cast<size_t>(f)] = depth[static_cast<size_t>(m.frameParent(f))] + 1;
    }
  }
  /// Frames from `f` up to (excluding) `stop`, nearest first.
  std::vector<int> pathUp(int f, int stop) const {
    std::vector<int> p;
    for (int x = f; x >= 0 && x != stop; x = m.frameParent(x)) p.push_back(x);
    return p;
  }
  bool inSubtree(int f, int top) const {
    for (int x = f; x >= 0; x = m.frameParent(x))
      if (x == top) return true;
    return false;
  }
  std::vector<int> subtree(int top) const {
    std::vector<int> out{top};
    for (size_t i = 0; i < out.size(); ++i)
      for (int c : children[static_cast<size_t>(out[i])]) out.push_back(c);
    return out;
  }
  /// `top` and every frame below it through fixed joints only (one rigid body).
  std::vector<int> rigidGroup(int top) const {
    std::vector<int> out{top};
    for (size_t i = 0; i < out.size(); ++i)
      for (int c : children[static_cast<size_t>(out[i])])
        if (m.frameJoint(c) < 0) out.push_back(c);
    return out;
  }
  /// Actuated joints between `f` and the base, base first.
  std::vector<int> jointsToBase(int f) const {
    std::vector<int> j;
    for (int x = f; x > 0; x = m.frameParent(x))
      if (m.frameJoint(x) >= 0) j.push_back(m.frameJoint(x));
    std::reverse(j.begin(), j.end());
    return j;
  }
};

urdf::LinkConstSharedPtr urdfLink(const urdf::ModelInterface& u, const std::string& name) {
  return u.getLink(name);
}

std::vector<urdf::CollisionSharedPtr> collisionsOf(const urdf::Link& l) {
  std::vector<urdf::CollisionSharedPtr> c = l.collision_array;
  if (c.empty() && l.collision) c.push_back(l.collision);
  return c;
}

std::vector<urdf::VisualSharedPtr> visualsOf(const urdf::Link& l) {
  std::vector<urdf::VisualSharedPtr> v = l.visual_array;
  if (v.empty() && l.visual) v.push_back(l.visual);
  return v;
}

// ---- the sole ---------------------------------------------------------------------------

struct SoleFit {
  int foot_frame = -1;          ///< the link owning the lowest geometry
  Eigen::Vector3d centre_world; ///< rectangle centre on the contact surface, q = 0
  double half_length = 0.0, half_width = 0.0;
  std::string source;
};

SoleFit fitSole(const Tree& tree, const KinematicData& data0, const urdf::ModelInterface& u,
                const std::string& urdf_dir, const std::vector<int>& group, const std::string& side,
                int ankle_frame) {
  struct P {
    Eigen::Vector3d p;
    int frame;
  };
  std::vector<P> pts;
  std::vector<std::string> skipped;
  std::set<std::string> kinds;
  for (int f : group) {
    const auto link = urdfLink(u, tree.m.frameNames()[static_cast<size_t>(f)]);
    if (!link) continue;
    for (const auto& c : collisionsOf(*link)) {
      if (!c || !c->geometry) continue;
      std::string skip;
      const Eigen::Isometry3d T = framePose(data0, f) * toIsometry(c->origin);
      const auto local = geometryPoints(*c->geometry, urdf_dir, &skip, false);
      if (!skip.empty()) skipped.push_back(skip);
      const char* kind = c->geometry->type == urdf::Geometry::SPHERE     ? "spheres"
                         : c->geometry->type == urdf::Geometry::BOX      ? "boxes"
                         : c->geometry->type == urdf::Geometry::CYLINDER ? "cylinders"
                                                                         : "meshes";
      if (!local.empty()) kinds.insert(kind);
      for (const auto& q : local) {
        Eigen::Vector3d w = T * q;
        if (c->geometry->type == urdf::Geometry::SPHERE)
          w.z() -= static_cast<const urdf::Sphere&>(*c->geometry).radius;
        pts.push_back({w, f});
      }
    }
  }
  const std::string foot = tree.m.frameNames()[static_cast<size_t>(ankle_frame)];
  if (pts.empty()) {
    std::string why = "no collision geometry";
    if (!skipped.empty()) {
      why = "only meshes the tool cannot read (";
      for (size_t i = 0; i < skipped.size() && i < 3; ++i) why += (i ? ", " : "") + skipped[i];
      if (skipped.size() > 3) why += ", ...";
      why += "; STL files are read when the path resolves)";
    }
    throw SetupError("the " + side + " foot (link \"" + foot + "\" and the links fixed to it) has " + why +
                     ": no sole rectangle can be found; write frames." + side + "_sole: {link: " + foot +
                     ", xyz_m: [x, y, z], rpy_rad: [0, 0, 0]} (the centre of the contact surface, z up, "
                     "x forward) and sole.half_length_m / sole.half_width_m by hand, or add a box or "
                     "spheres under the foot in the URDF's <collision>");
  }
  double zmin = kInf;
  for (const auto& p : pts) zmin = std::min(zmin, p.p.z());
  double xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf;
  int owner = -1;
  for (const auto& p : pts) {
    if (p.p.z() > zmin + kContactTolerance_m) continue;
    xmin = std::min(xmin, p.p.x());
    xmax = std::max(xmax, p.p.x());
    ymin = std::min(ymin, p.p.y());
    ymax = std::max(ymax, p.p.y());
    if (owner < 0 && std::abs(p.p.z() - zmin) < 1e-9) owner = p.frame;
  }
  SoleFit s;
  s.foot_frame = owner >= 0 ? owner : ankle_frame;
  s.centre_world = Eigen::Vector3d(0.5 * (xmin + xmax), 0.5 * (ymin + ymax), zmin);
  s.half_length = 0.5 * (xmax - xmin);
  s.half_width = 0.5 * (ymax - ymin);
  for (const auto& k : kinds) s.source += (s.source.empty() ? "" : ", ") + k;
  s.source = "the lowest points of the " + s.source + " of link \"" +
             tree.m.frameNames()[static_cast<size_t>(s.foot_frame)] + "\" at q = 0";
  if (!skipped.empty()) s.source += " (" + std::to_string(skipped.size()) + " unreadable mesh(es) skipped)";
  return s;
}

// ---- mass matrix and reflected inertia ---------------------------------------------------

/// Floating-base joint-space mass matrix (nv x nv) from the frames' masses and inertias,
/// through the project's Jacobians (no armature).
Eigen::MatrixXd massMatrix(const KinematicModel& m, const KinematicData& d) {
  const int nv = m.nv();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nv, nv);
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp(3, nv);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, nv);
  for (int f = 0; f < m.numFrames(); ++f) {
    const double mass = m.frameMass(f);
    if (!(mass > 0.0)) continue;
    pointJacobian(m, d, f, m.frameComLocal(f), Jp);
    frameJacobian(m, d, f, J);
    const Eigen::Matrix3d R = framePose(d, f).linear();
    const Eigen::Matrix3d Iw = R * m.frameInertiaLocal(f) * R.transpose();
    const auto Jw = J.bottomRows<3>();
    M += mass * Jp.transpose() * Jp + Jw.transpose() * Iw * Jw;
  }
  return M;
}

/// Inertia about a joint's axis of the links beyond it (`beyond`: they swing, the base
/// held) or of all the others (the foot held, the rest of the robot turning about it).
double reflectedInertia(const KinematicModel& m, const KinematicData& d, const Tree& tree, int joint,
                        bool beyond = true) {
  const int top = m.jointFrame(joint);
  const Eigen::Vector3d a = d.joint_axis_world[static_cast<size_t>(joint)];
  const Eigen::Vector3d p = d.joint_anchor_world[static_cast<size_t>(joint)];
  double I = 0.0;
  std::vector<int> frames = tree.subtree(top);
  if (!beyond) {
    std::vector<int> rest;
    std::vector<bool> in(static_cast<size_t>(m.numFrames()), false);
    for (int f : frames) in[static_cast<size_t>(f)] = true;
    for (int f = 0; f < m.numFrames(); ++f)
      if (!in[static_cast<size_t>(f)]) rest.push_back(f);
    frames = rest;
  }
  for (int f : frames) {
    const double mass = m.frameMass(f);
    if (!(mass > 0.0)) continue;
    if (m.jointType(joint) == KinematicModel::JointType::Prismatic) {
      I += mass;
      continue;
    }
    const Eigen::Vector3d c = framePose(d, f) * m.frameComLocal(f);
    const Eigen::Matrix3d R = framePose(d, f).linear();
    I += mass * a.cross(c - p).squaredNorm() + a.dot(R * m.frameInertiaLocal(f) * R.transpose() * a);
  }
  return I;
}

StabilityFigure eulerStability(const KinematicModel& m, const Eigen::MatrixXd& M_links,
                               const std::vector<ServoModel>& servo, double h, bool kd_in_actuator) {
  const int n = m.numJoints();
  Eigen::MatrixXd M = M_links;
  for (int j = 0; j < n; ++j) M(6 + j, 6 + j) += servo[static_cast<size_t>(j)].armature_kgm2;
  const Eigen::MatrixXd Minv = M.inverse().bottomRightCorner(n, n);
  const Eigen::MatrixXd sym = 0.5 * (Minv + Minv.transpose());
  Eigen::VectorXd skd(n), skp(n);
  for (int j = 0; j < n; ++j) {
    skd[j] = kd_in_actuator ? std::sqrt(servo[static_cast<size_t>(j)].kd_Nms_per_rad) : 0.0;
    skp[j] = std::sqrt(servo[static_cast<size_t>(j)].kp_Nm_per_rad);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eb(h * skd.asDiagonal() * sym * skd.asDiagonal());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ea(h * h * skp.asDiagonal() * sym * skp.asDiagonal());
  const double b = eb.eigenvalues().maxCoeff();
  const double a = ea.eigenvalues().maxCoeff();
  Eigen::Index worst = 0;
  if (2.0 * b >= a)
    eb.eigenvectors().col(n - 1).cwiseAbs().maxCoeff(&worst);
  else
    ea.eigenvectors().col(n - 1).cwiseAbs().maxCoeff(&worst);
  StabilityFigure s;
  s.step_s = h;
  s.kd_in_actuator = kd_in_actuator;
  s.two_b_plus_a = 2.0 * b + a;
  s.worst_joint = m.jointNames()[static_cast<size_t>(worst)];
  return s;
}

double roundTo(double v, int significant) {
  if (!(v > 0.0)) return v;
  const double e = std::floor(std::log10(v)) - (significant - 1);
  const double p = std::pow(10.0, e);
  return std::round(v / p) * p;
}

// One soft sole's roll stiffness at least this fraction of m g h (docs/robot_setup.md;
// HRP-4 on the paper's 30 mm: 1.5).
constexpr double kMinRollStiffnessPerMgh = 0.4;

// ---- the servo rule -----------------------------------------------------------------------
//
// I: the inertia the joint moves at half-sitting, about its axis: the links beyond it
//     swinging, and for a leg joint the larger of that and the rest of the robot turning
//     about it on a planted foot (an ankle holds the whole body).
// kp = kKp * sqrt(effort) * I^0.2, clamped to [kKpMin, kKpMax]: a strong joint that moves a
//     large inertia is stiff (HRP-4's knee: 4000 Nm/rad), a weak one soft (its neck, wrists:
//     200). Fitted (least squares in log kp) to HRP-4's hand-written gains; the effort
//     exponent came out 0.45 and the inertia exponent 0.21, rounded to 1/2 and 1/5.
// armature = kp / kArmatureOmega^2: a rotor behind a gear whose bandwidth against its own
//     inertia is kArmatureOmega, i.e. sqrt(kp / armature) * 1 ms = 0.115 (HRP-4's hand-written
//     gains are at 0.10-0.126), so that the rotor alone never nears the stability bound.
// kd = 2 kZeta sqrt(kp (armature + I_swing)): critical damping of the joint with the links
//     beyond it swinging (as HRP-4's gains were chosen: zeta 0.97-1.16).
// damping = kDampingPerKp * kp: viscous friction (HRP-4: 2 Nms/rad at 4000 Nm/rad).
// Then the simulator's Euler bound (2 b + a <= 3, sim/world checkEulerStability) is
// evaluated on the full floating-base mass matrix at the standing scenario's 2.5 ms with kd
// in the actuator; above kStabilityTarget every armature is raised (kd recomputed) until it
// holds. The walking scenarios (5 ms, kd as joint damping) then have a far smaller 2 b + a.
constexpr double kKp = 180.0;
constexpr double kEffortExp = 0.5;
constexpr double kInertiaExp = 0.2;
constexpr double kKpMin = 50.0;
constexpr double kKpMax = 6000.0;
constexpr double kArmatureOmega = 115.0;
constexpr double kZeta = 1.0;
constexpr double kDampingPerKp = 5e-4;
constexpr double kStabilityTarget = 2.7;
constexpr double kStandingStep_s = 0.0025;
constexpr double kWalkingStep_s = 0.005;

// Leg joints also carry the robot in single support: the ground's reaction under the
// COM, the whole weight, has a moment |tau_ssp| about each leg joint's axis, and a position servo yields tau / kp under it. A stabilizer that moves the feet by
// millimetres needs that yield small: kp >= |tau_ssp| / kLoadYield_rad. This floor is what
// sets a light robot's hips and knees (the Unitree G1's hip roll carries 40 Nm 12 cm
// beside its foot: 5000 Nm/rad, where the effort rule gives 2100 and the robot falls).
constexpr double kLoadYield_rad = 0.008;

ServoModel servoRule(double effort, double inertia, double swing_inertia, double armature_scale,
                     double load_torque_Nm = 0.0) {
  ServoModel s;
  const double e = std::isfinite(effort) ? effort : 100.0;
  double kp = kKp * std::pow(e, kEffortExp) * std::pow(std::max(inertia, 1e-6), kInertiaExp);
  kp = std::max(kp, std::abs(load_torque_Nm) / kLoadYield_rad);
  kp = std::clamp(kp, kKpMin, kKpMax);
  kp = roundTo(kp, 2);
  s.kp_Nm_per_rad = kp;
  s.armature_kgm2 = roundTo(armature_scale * kp / (kArmatureOmega * kArmatureOmega), 2);
  s.kd_Nms_per_rad = roundTo(2.0 * kZeta * std::sqrt(kp * (s.armature_kgm2 + swing_inertia)), 2);
  s.damping_Nms_per_rad = roundTo(kDampingPerKp * kp, 1);
  return s;
}

// ---- inertia sanity -------------------------------------------------------------------------

void checkInertias(const KinematicModel& m, const urdf::ModelInterface& u, const std::string& urdf_dir,
                   std::vector<InertiaIssue>& issues) {
  const Tree tree(m);
  for (int f = 0; f < m.numFrames(); ++f) {
    const std::string& name = m.frameNames()[static_cast<size_t>(f)];
    const double mass = m.frameMass(f);
    if (!(mass > 0.0)) continue;
    const auto link = urdfLink(u, name);
    const Eigen::Matrix3d I = m.frameInertiaLocal(f);
    const Eigen::Vector3d com = m.frameComLocal(f);

    // The link's extent: primitive geometry (visual and collision), else its skeleton (the
    // origin, the child joints, the COM).
    std::vector<Eigen::Vector3d> geo;
    bool has_geometry = false;
    if (link) {
      auto add = [&](const urdf::Geometry& g, const urdf::Pose& origin) {
        const auto pts = geometryPoints(g, urdf_dir, nullptr, true);
        if (!pts.empty()) has_geometry = true;
        const Eigen::Isometry3d T = toIsometry(origin);
        for (const auto& p : pts) geo.push_back(T * p);
      };
      for (const auto& c : collisionsOf(*link))
        if (c && c->geometry) add(*c->geometry, c->origin);
      for (const auto& v : visualsOf(*link))
        if (v && v->geometry) add(*v->geometry, v->origin);
    }
    std::vector<Eigen::Vector3d> skeleton{Eigen::Vector3d::Zero()};
    for (int c : tree.children[static_cast<size_t>(f)]) skeleton.push_back(m.framePlacement(c).translation());
    double reach = 0.0;  // farthest point of the body from its COM
    for (const auto& p : has_geometry ? geo : skeleton) reach = std::max(reach, (p - com).norm());
    // Without primitive geometry (meshes, or nothing) the joints only bound the link from
    // below: a mesh reaches beyond them; flag only the clearly implausible.
    if (!has_geometry) reach = std::max(2.0 * reach, 0.15);

    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (I + I.transpose()));
    const Eigen::Vector3d pm = es.eigenvalues();  // ascending
    // Plausible value: a uniform box of the geometry's extent (or of the skeleton's).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = Eigen::Vector3d::Constant(-kInf);
    for (const auto& p : has_geometry ? geo : skeleton) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    Eigen::Vector3d size = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(0.02));
    if (!has_geometry) size = size.cwiseMax(Eigen::Vector3d::Constant(0.05));
    const Eigen::Vector3d box(mass * (size.y() * size.y() + size.z() * size.z()) / 12.0,
                              mass * (size.x() * size.x() + size.z() * size.z()) / 12.0,
                              mass * (size.x() * size.x() + size.y() * size.y()) / 12.0);
    const std::string box_text = "about ixx=" + fmt(box.x(), 3) + " iyy=" + fmt(box.y(), 3) + " izz=" +
                                 fmt(box.z(), 3) + " kg m^2 (a uniform " + fmt(mass, 3) + " kg box of " +
                                 fmt(size.x(), 2) + " x " + fmt(size.y(), 2) + " x " + fmt(size.z(), 2) +
                                 " m" + (has_geometry ? ", the link's geometry" : ", its joints' spread") + ")";

    const bool frame_like = !has_geometry && tree.children[static_cast<size_t>(f)].empty() && m.frameJoint(f) < 0;
    if (std::abs(mass - 1.0) < 1e-9 && frame_like) {
      issues.push_back({name, "1 kg on a link with no geometry and no child, fixed to its parent: a placeholder on a frame link",
                        "remove its <inertial> (a massless frame) or give the part's real mass"});
      continue;
    }
    if (!(pm[0] > 0.0)) {
      issues.push_back({name, "inertia not positive definite (principal moments " + fmt(pm[0], 3) + ", " +
                                  fmt(pm[1], 3) + ", " + fmt(pm[2], 3) + " kg m^2)",
                        box_text});
      continue;
    }
    if ((I - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 0.05 && mass < 20.0) {
      issues.push_back({name, "identity inertia (1 kg m^2 about each axis) on a " + fmt(mass, 3) +
                                  " kg link: a placeholder",
                        box_text});
      continue;
    }
    if (pm[0] + pm[1] < pm[2] * (1.0 - 1e-6)) {
      issues.push_back({name, "principal moments " + fmt(pm[0], 3) + ", " + fmt(pm[1], 3) + ", " + fmt(pm[2], 3) +
                                  " kg m^2 break the triangle inequality (" + fmt(pm[0], 3) + " + " + fmt(pm[1], 3) +
                                  " < " + fmt(pm[2], 3) + "): no body has them",
                        box_text});
      continue;
    }
    const double gyration = std::sqrt(pm[2] / mass);
    if (gyration > reach) {
      issues.push_back({name, "radius of gyration " + fmt(gyration, 3) + " m larger than the link (" +
                                  (has_geometry ? "its geometry reaches " : "its joints reach about ") +
                                  fmt(reach, 3) + " m from its COM)",
                        box_text});
    }
  }
}

}  // namespace

std::string servoRuleText() {
  return "I = the inertia the joint moves about its axis at half-sitting (leg joints: the larger of the leg "
         "beyond it swinging and the robot above it on a planted foot), kp = " + fmt(kKp) + " sqrt(effort) I^" +
         fmt(kInertiaExp) + ", for leg joints at least |tau_ssp| / " + fmt(kLoadYield_rad) +
         " rad (tau_ssp: the whole weight up under the COM, about the joint's axis), in [" + fmt(kKpMin) + ", " + fmt(kKpMax) + "], armature = kp / " + fmt(kArmatureOmega) +
         "^2, kd = 2 sqrt(kp (armature + I_swing)) (critical), damping = " + fmt(kDampingPerKp) + " kp";
}

RobotProposal proposeRobot(const SetupOptions& opt) {
  RobotProposal out;
  out.urdf_path = opt.urdf_path;
  out.friction = opt.friction;
  if (!(opt.knee_deg > 0.0 && opt.knee_deg < 150.0))
    throw SetupError("--knee-deg: expected a bend in (0, 150) deg, got " + fmt(opt.knee_deg));
  if (opt.com_height_m && !(*opt.com_height_m > 0.05 && *opt.com_height_m < 5.0))
    throw SetupError("--com-height-m: expected a height in (0.05, 5) m, got " + fmt(*opt.com_height_m));

  const std::string xml = readFile(opt.urdf_path, "the URDF");
  const std::string urdf_dir = directoryOf(opt.urdf_path);
  urdf::ModelInterfaceSharedPtr u;
  try {
    u = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    throw SetupError(opt.urdf_path + ": not a valid URDF: " + e.what());
  }
  if (!u || !u->getRoot()) throw SetupError(opt.urdf_path + ": not a valid URDF (urdfdom rejected it)");
  out.name = opt.name.empty() ? u->getName() : opt.name;
  if (out.name.empty()) out.name = "robot";

  std::optional<KinematicModel> model0;
  try {
    model0.emplace(KinematicModel::fromUrdfFile(opt.urdf_path, ""));
  } catch (const std::exception& e) {
    throw SetupError(opt.urdf_path + ": " + e.what());
  }
  const KinematicModel& m0 = *model0;
  const Tree tree(m0);
  if (m0.numJoints() == 0)
    throw SetupError(opt.urdf_path + ": the URDF has no actuated joint (revolute, continuous or prismatic): "
                     "a walking robot needs two legs of 6 joints each");

  // 1. The floating base: the root, unless it is a massless placeholder fixed to one child.
  int base = 0;
  while (!(m0.frameMass(base) > 0.0) && tree.children[static_cast<size_t>(base)].size() == 1 &&
         m0.frameJoint(tree.children[static_cast<size_t>(base)][0]) < 0)
    base = tree.children[static_cast<size_t>(base)][0];
  const std::string& root_name = m0.frameNames()[0];
  out.base_link = m0.frameNames()[static_cast<size_t>(base)];
  if (base != 0)
    throw SetupError(opt.urdf_path + ": the root link \"" + root_name + "\" is a massless link fixed to \"" +
                     out.base_link + "\"; softwalk's floating base must be the URDF's root link (the "
                     "kinematic model and the simulator float the root): remove link \"" + root_name +
                     "\" and its joint to \"" + out.base_link + "\" from the URDF and run again");

  KinematicData d0(m0);
  forwardKinematics(m0, d0, Eigen::Isometry3d::Identity(), Eigen::VectorXd::Zero(m0.numJoints()));

  // 2. The legs: the lowest links at q = 0 with >= 6 actuated joints from the base.
  std::vector<int> order;
  for (int f = 1; f < m0.numFrames(); ++f) order.push_back(f);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return framePose(d0, a).translation().z() < framePose(d0, b).translation().z();
  });
  std::array<int, 2> tip{{-1, -1}};  // per found leg, in order found
  std::array<std::vector<int>, 2> chain;
  int longest_frame = -1;
  size_t longest = 0;
  for (int f : order) {
    const auto joints = tree.jointsToBase(f);
    if (joints.size() > longest) {
      longest = joints.size();
      longest_frame = f;
    }
    if (joints.size() < 6) continue;
    std::vector<int> six(joints.end() - 6, joints.end());
    const double y = framePose(d0, f).translation().y();
    if (tip[0] < 0) {
      if (std::abs(y) < 1e-4) continue;  // on the mid-plane: not a left or right foot
      tip[0] = f;
      chain[0] = six;
      continue;
    }
    const double y0 = framePose(d0, tip[0]).translation().y();
    if (y * y0 >= 0.0 || std::abs(y) < 1e-4) continue;
    bool shared = false;
    for (int j : six)
      if (std::find(chain[0].begin(), chain[0].end(), j) != chain[0].end()) shared = true;
    if (shared) continue;
    tip[1] = f;
    chain[1] = six;
    break;
  }
  if (tip[0] < 0) {
    throw SetupError(opt.urdf_path + ": no leg found: a leg is a chain of at least 6 actuated joints from the base \"" +
                     out.base_link + "\" to a link low at q = 0, off the mid-plane; the longest chain has " +
                     std::to_string(longest) + " actuated joint(s) (to link \"" +
                     (longest_frame >= 0 ? m0.frameNames()[static_cast<size_t>(longest_frame)] : std::string("-")) + "\")");
  }
  if (tip[1] < 0) {
    const double y0 = framePose(d0, tip[0]).translation().y();
    throw SetupError(opt.urdf_path + ": one leg only: found the chain from \"" + out.base_link + "\" to \"" +
                     m0.frameNames()[static_cast<size_t>(tip[0])] + "\" (" + (y0 > 0 ? "left" : "right") +
                     ", y = " + fmt(y0, 3) + " m at q = 0) but no second chain of at least 6 actuated joints "
                     "to a low link on the " + (y0 > 0 ? "right (y < 0)" : "left (y > 0)") +
                     " side, with joints of its own; softwalk needs a biped");
  }
  const bool first_is_left = framePose(d0, tip[0]).translation().y() > 0.0;
  std::array<std::vector<int>, 2> leg_idx;
  leg_idx[index(Side::Left)] = first_is_left ? chain[0] : chain[1];
  leg_idx[index(Side::Right)] = first_is_left ? chain[1] : chain[0];
  for (Side s : kSides)
    for (int j : leg_idx[static_cast<size_t>(index(s))])
      out.leg_joints[static_cast<size_t>(index(s))].push_back(m0.jointNames()[static_cast<size_t>(j)]);

  // 3. Frames. The foot: the child of the last leg joint and everything fixed to it.
  std::array<int, 2> ankle_frame{}, hip_frame{};
  std::array<SoleFit, 2> sole_fit;
  std::array<std::string, 2> sole_link;
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    const std::string side = toString(s);
    ankle_frame[k] = m0.jointFrame(leg_idx[k].back());
    hip_frame[k] = m0.jointFrame(leg_idx[k].front());
    const auto group = tree.rigidGroup(ankle_frame[k]);
    sole_fit[k] = fitSole(tree, d0, *u, urdf_dir, group, side, ankle_frame[k]);
    out.foot_link[k] = m0.frameNames()[static_cast<size_t>(sole_fit[k].foot_frame)];
    for (int f : group)
      if (lower(m0.frameNames()[static_cast<size_t>(f)]).find("sole") != std::string::npos) {
        sole_link[k] = m0.frameNames()[static_cast<size_t>(f)];
        break;
      }
    FrameProposal& sp = out.sole[k];
    if (!sole_link[k].empty()) {
      sp.link = sole_link[k];
      sp.comment = "the URDF's sole link";
      const Eigen::Isometry3d& T = framePose(d0, m0.frameIndex(sole_link[k]));
      const Eigen::Vector3d off = T.translation() - sole_fit[k].centre_world;
      const double tilt = std::acos(std::clamp(T.linear().col(2).z(), -1.0, 1.0));
      if (off.norm() > 2e-3 || tilt > 1e-3)
        out.warnings.push_back("frames." + side + "_sole: the URDF's link \"" + sole_link[k] + "\" is " +
                               fmt(off.norm() * 1000.0, 3) + " mm from the centre of the foot's contact rectangle (" +
                               sole_fit[k].source + ") and tilted " + fmt(tilt * 180.0 / kPi, 3) +
                               " deg; the simulator centres the sole rectangle on the sole frame");
    } else {
      const Eigen::Isometry3d& Tf = framePose(d0, sole_fit[k].foot_frame);
      sp.link = out.foot_link[k];
      sp.offset = true;
      sp.xyz_m = Tf.inverse() * sole_fit[k].centre_world;
      sp.rpy_rad = rpyOf(Tf.linear().transpose());
      sp.comment = "centre of " + sole_fit[k].source;
      sp.guess = "the contact rectangle of the collision shapes; measure the real sole (its centre and bottom)";
    }

    // F/T: a link named like one on the leg chain or the foot, else the ankle joint's origin.
    std::string ft;
    for (int f : tree.pathUp(ankle_frame[k], m0.frameParent(hip_frame[k])))
      if (looksLikeFtSensor(m0.frameNames()[static_cast<size_t>(f)])) ft = m0.frameNames()[static_cast<size_t>(f)];
    for (int f : group)
      if (ft.empty() && looksLikeFtSensor(m0.frameNames()[static_cast<size_t>(f)]))
        ft = m0.frameNames()[static_cast<size_t>(f)];
    FrameProposal& fp = out.ft_sensor[k];
    if (!ft.empty()) {
      fp.link = ft;
      fp.comment = "the URDF's F/T sensor link";
    } else {
      const Eigen::Isometry3d T = framePose(d0, sole_fit[k].foot_frame).inverse() * framePose(d0, ankle_frame[k]);
      fp.link = out.foot_link[k];
      fp.offset = true;
      fp.xyz_m = T.translation();
      fp.rpy_rad = rpyOf(T.linear());
      fp.comment = "at the ankle joint " + m0.jointNames()[static_cast<size_t>(leg_idx[k].back())] + "'s origin";
      fp.guess = "the URDF has no F/T link; the real robot's sensor frame goes here (or the frame its "
                 "force estimate is given in)";
    }
  }
  // IMU: a link named like one, fixed to the base.
  for (int f = 1; f < m0.numFrames() && out.imu.link.empty(); ++f)
    if (lower(m0.frameNames()[static_cast<size_t>(f)]).find("imu") != std::string::npos &&
        tree.jointsToBase(f).empty()) {
      out.imu.link = m0.frameNames()[static_cast<size_t>(f)];
      out.imu.comment = "the URDF's IMU link, fixed to the base";
    }
  if (out.imu.link.empty()) {
    out.imu.link = out.base_link;
    out.imu.offset = true;
    out.imu.comment = "the base link's origin";
    out.imu.guess = "the URDF has no IMU link fixed to the base; put the real IMU's position and axes here";
  }
  // Torso: a link named like one off the legs, else the heaviest upper chain up to where it branches.
  auto in_leg = [&](int f) { return tree.inSubtree(f, hip_frame[0]) || tree.inSubtree(f, hip_frame[1]); };
  int torso = -1;
  for (int f = 1; f < m0.numFrames(); ++f)
    if (!in_leg(f) && lower(m0.frameNames()[static_cast<size_t>(f)]).find("torso") != std::string::npos &&
        (torso < 0 || tree.depth[static_cast<size_t>(f)] < tree.depth[static_cast<size_t>(torso)]))
      torso = f;
  if (torso >= 0) {
    out.torso.link = m0.frameNames()[static_cast<size_t>(torso)];
    out.torso.comment = "the URDF's torso link";
  } else {
    int cur = base;
    for (;;) {
      int next = -1;
      int massive = 0;
      for (int c : tree.children[static_cast<size_t>(cur)]) {
        if (in_leg(c) || !(m0.subtreeMass(c) > 0.0)) continue;
        ++massive;
        if (next < 0 || m0.subtreeMass(c) > m0.subtreeMass(next)) next = c;
      }
      if (next < 0 || (cur != base && massive > 1)) break;
      cur = next;
      if (tree.children[static_cast<size_t>(cur)].empty()) break;
    }
    out.torso.link = m0.frameNames()[static_cast<size_t>(cur)];
    out.torso.comment = cur == base ? "the base: no upper body found" : "the heaviest upper-body chain's link where it branches";
    out.torso.guess = "no link named like a torso; the link the whole-body kinematics keeps upright";
  }

  // The sole rectangle: one for both feet.
  const double hl0 = sole_fit[0].half_length, hl1 = sole_fit[1].half_length;
  const double hw0 = sole_fit[0].half_width, hw1 = sole_fit[1].half_width;
  if (std::abs(hl0 - hl1) > 1e-3 || std::abs(hw0 - hw1) > 1e-3)
    out.warnings.push_back("sole: the feet's contact rectangles differ (left " + fmt(2 * hl0, 3) + " x " + fmt(2 * hw0, 3) +
                           " m, right " + fmt(2 * hl1, 3) + " x " + fmt(2 * hw1, 3) + " m); the smaller is used");
  out.sole_half_length_m = std::min(hl0, hl1);
  out.sole_half_width_m = std::min(hw0, hw1);
  out.sole_source = sole_fit[0].source;
  if (out.sole_half_length_m < 0.01 || out.sole_half_width_m < 0.01)
    throw SetupError(opt.urdf_path + ": the " + std::string(hl0 < 0.01 || hw0 < 0.01 ? "left" : "right") +
                     " foot (link \"" + out.foot_link[hl0 < 0.01 || hw0 < 0.01 ? 0 : 1] +
                     "\") touches the ground on a rectangle of " + fmt(2 * out.sole_half_length_m, 3) + " x " +
                     fmt(2 * out.sole_half_width_m, 3) + " m (" + out.sole_source +
                     "): expected at least 0.02 x 0.02 m; write sole.half_length_m / half_width_m and frames.*_sole by hand");

  // 4. The project's model with the proposed frames, as the controller will build it.
  RobotDescription desc;
  desc.urdf_path = opt.urdf_path;
  desc.base_link = out.base_link;
  const auto frame_name = [&](const FrameProposal& p, const std::string& key) {
    if (!p.offset) return p.link;
    FixedFrame ff;
    ff.name = "softwalk_" + key;
    ff.link = p.link;
    for (int i = 0; i < 3; ++i) {
      ff.xyz_m[static_cast<size_t>(i)] = p.xyz_m[i];
      ff.rpy_rad[static_cast<size_t>(i)] = p.rpy_rad[i];
    }
    ff.source = "frames." + key + " proposed by softwalk-robot-setup";
    desc.fixed_frames.push_back(ff);
    return ff.name;
  };
  const std::array<std::string, 2> sole_frame_name{frame_name(out.sole[0], "left_sole"),
                                                   frame_name(out.sole[1], "right_sole")};
  frame_name(out.ft_sensor[0], "left_ft_sensor");
  frame_name(out.ft_sensor[1], "right_ft_sensor");
  frame_name(out.imu, "imu");
  std::optional<KinematicModel> model;
  try {
    model.emplace(KinematicModel::fromRobot(desc));
  } catch (const std::exception& e) {
    throw SetupError(opt.urdf_path + ": " + e.what());
  }
  const KinematicModel& m = *model;
  const Tree mtree(m);
  out.total_mass_kg = m.totalMass();
  KinematicData d(m);
  const int n = m.numJoints();
  std::array<std::array<int, 6>, 2> leg{};
  for (int s = 0; s < 2; ++s)
    for (int i = 0; i < 6; ++i)
      leg[static_cast<size_t>(s)][static_cast<size_t>(i)] = m.jointIndex(out.leg_joints[static_cast<size_t>(s)][static_cast<size_t>(i)]);
  const std::array<int, 2> sole_frame{m.frameIndex(sole_frame_name[0]), m.frameIndex(sole_frame_name[1])};

  // 5. Half-sitting: upper body at 0 (or the nearest limit), the legs by Gauss-Newton on
  // 12 equations in the 12 leg joints: each sole level with zero yaw (3 + 3), at its q = 0
  // lateral position (2), both under the COM in x (2), at the same height (1), and the
  // mean knee angle at the bend (or the COM at its height above the soles) (1).
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    q[j] = std::clamp(0.0, m.jointLower()[j], m.jointUpper()[j]);
    if (q[j] != 0.0) out.upper_body_clamped.push_back(m.jointNames()[static_cast<size_t>(j)]);
  }
  forwardKinematics(m, d, Eigen::Isometry3d::Identity(), q);
  std::array<double, 2> y0{framePose(d, sole_frame[0]).translation().y(),
                           framePose(d, sole_frame[1]).translation().y()};
  if (opt.stance_width_m) {
    // About the q = 0 midpoint, so an asymmetric URDF keeps its own centre line.
    const double mid = 0.5 * (y0[0] + y0[1]);
    y0 = {mid + 0.5 * *opt.stance_width_m, mid - 0.5 * *opt.stance_width_m};
  }
  const std::array<int, 2> knee{leg[0][3], leg[1][3]};
  // Bend direction: the side of zero the knee's range mostly lies on.
  const auto knee_sign = [&](int j) {
    const double lo = m.jointLower()[j], hi = m.jointUpper()[j];
    return (std::isfinite(hi) ? hi : 3.0) >= (std::isfinite(lo) ? -lo : 3.0) ? 1.0 : -1.0;
  };
  const double knee_target = knee_sign(knee[0]) * opt.knee_deg * kPi / 180.0;
  for (int s = 0; s < 2; ++s) q[knee[static_cast<size_t>(s)]] = knee_sign(knee[static_cast<size_t>(s)]) * opt.knee_deg * kPi / 180.0;
  // Joints clamped off zero were listed above only for the upper body.
  {
    std::vector<std::string> upper;
    for (const auto& name : out.upper_body_clamped) {
      bool is_leg = false;
      for (const auto& l : out.leg_joints)
        if (std::find(l.begin(), l.end(), name) != l.end()) is_leg = true;
      if (!is_leg) upper.push_back(name);
    }
    out.upper_body_clamped = upper;
  }

  Eigen::Matrix<double, 6, Eigen::Dynamic> Jf(6, m.nv());
  std::array<Eigen::Matrix<double, 6, Eigen::Dynamic>, 2> Js{Jf, Jf};
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jc(3, m.nv());
  Eigen::Matrix<double, 12, 12> A;
  Eigen::Matrix<double, 12, 1> r;
  double residual = kInf;
  for (int it = 0; it < 300; ++it) {
    forwardKinematics(m, d, Eigen::Isometry3d::Identity(), q);
    for (int s = 0; s < 2; ++s) frameJacobian(m, d, sole_frame[static_cast<size_t>(s)], Js[static_cast<size_t>(s)]);
    comJacobian(m, d, Jc);
    const Eigen::Vector3d com = centerOfMass(d);
    const Eigen::Vector3d pl = framePose(d, sole_frame[0]).translation();
    const Eigen::Vector3d pr = framePose(d, sole_frame[1]).translation();
    A.setZero();
    const auto cols = [&](int row, const auto& Jrow) {
      for (int s = 0; s < 2; ++s)
        for (int i = 0; i < 6; ++i)
          A(row, 6 * s + i) = Jrow(6 + leg[static_cast<size_t>(s)][static_cast<size_t>(i)]);
    };
    for (int s = 0; s < 2; ++s) {
      const auto ss = static_cast<size_t>(s);
      const Eigen::Vector3d e = rotationVector(framePose(d, sole_frame[ss]).linear());
      for (int a = 0; a < 3; ++a) {
        r[3 * s + a] = e[a];
        cols(3 * s + a, Js[ss].row(3 + a));
      }
      const Eigen::Vector3d p = s == 0 ? pl : pr;
      r[6 + s] = p.y() - y0[ss];
      cols(6 + s, Js[ss].row(1));
      r[8 + s] = p.x() - com.x();
      const Eigen::RowVectorXd jx = Js[ss].row(0) - Jc.row(0);
      cols(8 + s, jx);
    }
    r[10] = pl.z() - pr.z();
    const Eigen::RowVectorXd jz = Js[0].row(2) - Js[1].row(2);
    cols(10, jz);
    if (opt.com_height_m) {
      r[11] = com.z() - 0.5 * (pl.z() + pr.z()) - *opt.com_height_m;
      const Eigen::RowVectorXd jh = Jc.row(2) - 0.5 * (Js[0].row(2) + Js[1].row(2));
      cols(11, jh);
    } else {
      r[11] = 0.5 * (q[knee[0]] + q[knee[1]]) - knee_target;
      A(11, 3) = 0.5;
      A(11, 9) = 0.5;
      // Knee signs may differ between the legs (mirrored axes): bend each its own way.
      if (knee_sign(knee[1]) != knee_sign(knee[0])) {
        r[11] = 0.5 * (q[knee[0]] - q[knee[1]]) - knee_target;
        A(11, 9) = -0.5;
      }
    }
    residual = r.norm();
    if (residual < 1e-13) break;
    const Eigen::Matrix<double, 12, 12> H = A.transpose() * A + 1e-10 * Eigen::Matrix<double, 12, 12>::Identity();
    Eigen::Matrix<double, 12, 1> dq = -H.ldlt().solve(A.transpose() * r);
    const double biggest = dq.cwiseAbs().maxCoeff();
    if (biggest > 0.2) dq *= 0.2 / biggest;
    if (!dq.allFinite()) break;
    for (int s = 0; s < 2; ++s)
      for (int i = 0; i < 6; ++i) q[leg[static_cast<size_t>(s)][static_cast<size_t>(i)]] += dq[6 * s + i];
  }
  if (!(residual < 1e-9))
    throw SetupError(opt.urdf_path + ": no half-sitting found for " +
                     (opt.com_height_m ? "a COM height of " + fmt(*opt.com_height_m) + " m" : "a knee bend of " + fmt(opt.knee_deg) + " deg") +
                     " (soles level at " + (opt.stance_width_m ? fmt(*opt.stance_width_m) + " m apart" : std::string("their q = 0 lateral spacing")) +
                     ", the COM above their middle; residual " +
                     fmt(residual, 3) + "): try another --knee-deg or --com-height-m");
  for (int s = 0; s < 2; ++s)
    for (int i = 0; i < 6; ++i) {
      const int j = leg[static_cast<size_t>(s)][static_cast<size_t>(i)];
      // Wrap revolute angles into (-pi, pi] where the joint allows it.
      if (m.jointType(j) == KinematicModel::JointType::Revolute)
        while (q[j] > kPi) q[j] -= 2 * kPi;
      if (m.jointType(j) == KinematicModel::JointType::Revolute)
        while (q[j] <= -kPi) q[j] += 2 * kPi;
      if (q[j] < m.jointLower()[j] - 1e-9 || q[j] > m.jointUpper()[j] + 1e-9)
        throw SetupError(opt.urdf_path + ": joint \"" + m.jointNames()[static_cast<size_t>(j)] +
                         "\" would be at " + fmt(q[j] * 180.0 / kPi) + " deg in half-sitting, outside its limits [" +
                         fmt(m.jointLower()[j] * 180.0 / kPi) + ", " + fmt(m.jointUpper()[j] * 180.0 / kPi) +
                         "] deg (" + (opt.com_height_m ? "--com-height-m " + fmt(*opt.com_height_m) : "--knee-deg " + fmt(opt.knee_deg)) +
                         "); try another knee bend or COM height");
    }
  forwardKinematics(m, d, Eigen::Isometry3d::Identity(), q);
  {
    const Eigen::Vector3d pl = framePose(d, sole_frame[0]).translation();
    const Eigen::Vector3d pr = framePose(d, sole_frame[1]).translation();
    const Eigen::Vector3d com = centerOfMass(d);
    out.com_height_m = com.z() - 0.5 * (pl.z() + pr.z());
    out.stance_width_m = pl.y() - pr.y();
    out.com_minus_soles_x_m = com.x() - 0.5 * (pl.x() + pr.x());
    out.knee_rad = q[knee[0]];
    if (!(out.com_height_m > 0.0))
      throw SetupError(opt.urdf_path + ": the COM is below the soles in half-sitting: the legs found (" +
                       out.leg_joints[0].front() + " ... " + out.leg_joints[0].back() + ") may not be legs");
    if (std::abs(q[knee[0]]) > 1e-9 && std::abs(std::abs(q[knee[0]]) - std::abs(q[knee[1]])) > 1e-3)
      out.warnings.push_back("half_sitting_deg: the knees differ (" + fmt(q[knee[0]] * 180 / kPi) + " / " +
                             fmt(q[knee[1]] * 180 / kPi) + " deg) to put both soles at one height: the legs are not mirror images");
  }
  {
    // The paper's foam (E 0.32 MPa, 30 mm on HRP-4) under this rectangle: roll stiffness
    // E l w^3 / (12 h) against m g h of the robot on one foot. On a soft sole the CoP moves
    // by tilting the foot: with the roll stiffness far below m g h, reaching the sole's
    // edge takes a tilt the admittance's offset limit (0.2 rad) does not allow and the body
    // rolls with it (the G1's 6 cm sole on 30 mm: 33 Nm/rad against 238; its gravel walks
    // fell 3 in 40 at 15 mm, 1 in 40 at 10 mm). So a narrow sole gets a thinner layer of
    // the same foam, roll stiffness at least kMinRollStiffnessPerMgh m g h, in 5 mm steps,
    // at least 10 mm (the simulated pads' radius).
    const double l = 2.0 * out.sole_half_length_m, w = 2.0 * out.sole_half_width_m;
    const double roll = 0.32e6 * l * w * w * w / (12.0 * 0.03);
    const double mgh = m.totalMass() * kGravity * out.com_height_m;
    double t = 0.03;
    if (roll < kMinRollStiffnessPerMgh * mgh)
      t = std::max(0.01, 0.005 * std::floor(0.03 * roll / (kMinRollStiffnessPerMgh * mgh) / 0.005 + 1e-9));
    out.soft_sole_thickness_m = t;
    out.soft_sole_roll_Nm_per_rad = roll * 0.03 / t;
    if (out.soft_sole_roll_Nm_per_rad < kMinRollStiffnessPerMgh * mgh)
      out.warnings.push_back("sole: " + fmt(l, 3) + " x " + fmt(w, 3) + " m is narrow for this robot: even on " +
                             fmt(1000.0 * t, 2) + " mm of the paper's foam one sole's roll stiffness is " +
                             fmt(out.soft_sole_roll_Nm_per_rad, 3) + " Nm/rad against m g h = " + fmt(mgh, 3) +
                             " Nm/rad (HRP-4 on 30 mm: 437 against 291), and the walk may tip over sideways; if the "
                             "real foot is wider than its collision shapes, widen sole.half_width_m");
  }
  for (int j = 0; j < n; ++j) out.half_sitting_rad.emplace_back(m.jointNames()[static_cast<size_t>(j)], q[j]);

  // 6. Servos from the reflected inertia and the effort, then the simulator's Euler bound.
  // Leg joints see two inertias: the links beyond them swinging (a swing leg) and the rest
  // of the robot turning about them on a planted foot (stance); the servo must hold the
  // larger. Gravity torques: double support, each sole carrying half the weight at its
  // centre (the COM is above their middle).
  const Eigen::MatrixXd M = massMatrix(m, d);
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp(3, m.nv());
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.nv());
  for (int f = 0; f < m.numFrames(); ++f) {
    if (!(m.frameMass(f) > 0.0)) continue;
    pointJacobian(m, d, f, m.frameComLocal(f), Jp);
    g += Jp.row(2).transpose() * m.frameMass(f) * kGravity;
  }
  for (int s = 0; s < 2; ++s) {
    frameJacobian(m, d, sole_frame[static_cast<size_t>(s)], Jf);
    g -= Jf.row(2).transpose() * (0.5 * m.totalMass() * kGravity);
  }
  std::vector<double> inertia(static_cast<size_t>(n)), swing(static_cast<size_t>(n)), stance(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    const auto ju = static_cast<size_t>(j);
    swing[ju] = reflectedInertia(m, d, mtree, j, true);
    bool is_leg = false;
    for (const auto& l : leg)
      for (int k : l) is_leg = is_leg || k == j;
    stance[ju] = is_leg ? reflectedInertia(m, d, mtree, j, false) : 0.0;
    inertia[ju] = std::max(swing[ju], stance[ju]);
  }
  if (std::getenv("SOFTWALK_SETUP_DEBUG"))
    for (int j = 0; j < n; ++j)
      std::fprintf(stderr, "debug %s effort %g swing %g stance %g gravity %g\n", m.jointNames()[static_cast<size_t>(j)].c_str(),
                   m.jointEffortLimit()[j], swing[static_cast<size_t>(j)], stance[static_cast<size_t>(j)], g[6 + j]);
  // Single-support load: the whole weight comes up through the stance sole under the COM.
  // From half-sitting the pelvis moves sideways over the foot by dy and the leg leans about
  // the ankle: a joint at height h above the sole moves by dy h / h_hip (the hips with the
  // pelvis, the ankle not at all), the COM by dy.
  std::vector<double> load(static_cast<size_t>(n), 0.0);
  const Eigen::Vector3d weight_up(0.0, 0.0, m.totalMass() * kGravity);
  const Eigen::Vector3d com_hs = centerOfMass(d);
  for (int s = 0; s < 2; ++s) {
    const Eigen::Vector3d sole = framePose(d, sole_frame[static_cast<size_t>(s)]).translation();
    const double dy = sole.y() - com_hs.y();
    const double h_hip = std::max(1e-3, d.joint_anchor_world[static_cast<size_t>(leg[static_cast<size_t>(s)][0])].z() - sole.z());
    for (int j : leg[static_cast<size_t>(s)]) {
      const auto ju = static_cast<size_t>(j);
      const Eigen::Vector3d& anchor = d.joint_anchor_world[ju];
      const double lean = std::clamp((anchor.z() - sole.z()) / h_hip, 0.0, 1.0);
      Eigen::Vector3d lever = com_hs - anchor;
      lever.y() += dy * (1.0 - lean);
      if (m.jointType(j) == KinematicModel::JointType::Revolute)
        load[ju] = lever.cross(weight_up).dot(d.joint_axis_world[ju]);
    }
  }
  double armature_scale = 1.0;
  std::vector<ServoModel> servo(static_cast<size_t>(n));
  for (int attempt = 0; attempt < 40; ++attempt) {
    for (int j = 0; j < n; ++j)
      servo[static_cast<size_t>(j)] = servoRule(m.jointEffortLimit()[j], inertia[static_cast<size_t>(j)],
                                                swing[static_cast<size_t>(j)], armature_scale,
                                                load[static_cast<size_t>(j)]);
    const StabilityFigure st = eulerStability(m, M, servo, kStandingStep_s, true);
    if (st.two_b_plus_a <= kStabilityTarget) break;
    armature_scale *= 1.2;
  }
  if (armature_scale > 1.0)
    out.warnings.push_back("servo: armatures raised " + fmt(armature_scale, 3) +
                           "x above the rule to keep the simulator's Euler step stable at 2.5 ms");
  out.stability.push_back(eulerStability(m, M, servo, 0.001, true));
  out.stability.push_back(eulerStability(m, M, servo, kStandingStep_s, true));
  out.stability.push_back(eulerStability(m, M, servo, kWalkingStep_s, false));
  for (const auto& st : out.stability)
    if (st.two_b_plus_a > 3.0)
      out.warnings.push_back("servo: 2 b + a = " + fmt(st.two_b_plus_a, 3) + " > 3 at a " + fmt(st.step_s) +
                             " s step (mostly joint " + st.worst_joint + "): the simulator will refuse it");
  for (int j = 0; j < n; ++j) {
    ServoProposal sp;
    sp.joint = m.jointNames()[static_cast<size_t>(j)];
    sp.servo = servo[static_cast<size_t>(j)];
    sp.effort_Nm = m.jointEffortLimit()[j];
    sp.reflected_inertia_kgm2 = swing[static_cast<size_t>(j)];
    sp.stance_inertia_kgm2 = stance[static_cast<size_t>(j)];
    sp.gravity_torque_Nm = g[6 + j];
    sp.load_torque_Nm = load[static_cast<size_t>(j)];
    out.servo_details.push_back(sp);
  }
  // default: the most common servo (ties: the first in model order); the rest overrides.
  std::vector<std::pair<int, size_t>> counts;
  const auto same = [](const ServoModel& a, const ServoModel& b) {
    return a.kp_Nm_per_rad == b.kp_Nm_per_rad && a.kd_Nms_per_rad == b.kd_Nms_per_rad &&
           a.armature_kgm2 == b.armature_kgm2 && a.damping_Nms_per_rad == b.damping_Nms_per_rad;
  };
  size_t best = 0;
  int best_count = 0;
  for (size_t i = 0; i < servo.size(); ++i) {
    int c = 0;
    for (const auto& s2 : servo) c += same(servo[i], s2) ? 1 : 0;
    if (c > best_count) {
      best_count = c;
      best = i;
    }
  }
  out.servo_default = servo[best];
  for (int j = 0; j < n; ++j)
    if (!same(servo[static_cast<size_t>(j)], out.servo_default))
      out.servo_overrides.emplace_back(m.jointNames()[static_cast<size_t>(j)], servo[static_cast<size_t>(j)]);

  // 7. Inertia sanity on the URDF's own links.
  checkInertias(m0, *u, urdf_dir, out.inertia_issues);
  return out;
}

}  // namespace softwalk::setup
