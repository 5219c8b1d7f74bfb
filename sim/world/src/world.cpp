// URDF + RobotDescription + WorldOptions -> MJCF (see world.hpp for what the model holds).
//
// Modelling choices, and why:
//   - Bodies are written from urdfdom directly rather than letting MuJoCo import the URDF:
//     MuJoCo's URDF import fixes the root to the world and fuses fixed-joint links, which
//     would lose the sole/F-T/IMU frames and the sensor cut between ankle and foot.
//   - Inertia comes only from the URDF <inertial> (inertiafromgeom="false"): geoms would
//     otherwise add mass to massless frame links.
//   - PD servo: HRP-4's servos are PD position servos tau = kp (q* - q) + kd (qd* - qd),
//     saturated at the joint's effort. One `general` actuator per joint with gain kp and
//     affine bias [0, -kp, -kd] gives exactly tau = kp ctrl - kp q - kd qd; the HAL writes
//     ctrl = q* + (kd qd* + tau_ff) / kp, so the whole PD + feed-forward sum is clamped by
//     one forcerange = URDF effort, as on the real servo. Armature (rotor inertia through
//     the gear) and viscous damping are joint properties and act in every servo mode.
//     ServoDamping::Joint moves the servo's -kd qd into the joint damping (bias [0, -kp, 0],
//     damping + kd), where the Euler step treats it implicitly; the HAL shifts the force
//     range by kd qd at each write so that the servo's whole torque still stays within the
//     effort, and sets the joint damping per servo mode.
//   - Integrator: semi-implicit Euler by default. MuJoCo's Euler treats joint damping
//     implicitly but actuator forces (the servo's kd) explicitly. Its implicit integrator
//     treats kd implicitly too but costs about twice as much per step on this model
//     (MuJoCo 2.2 differentiates the whole velocity-dependent force, RNE included). Both are
//     explicit in the servo's kp. For m q'' = -kp q - kd q' stepped semi-implicitly with step
//     h, stability needs 2 b + a < 4 with a = kp h^2 / m, b = kd h / m; for the robot, m is
//     the free-floating mass matrix at half-sitting (checkEulerStability(), called by
//     finishLoadedModel(): it rejects Euler above 2 b + a = 3; HRP-4: 0.93 at 1 ms, 2.37 at
//     2.5 ms; with ServoDamping::Joint b = 0 and a = 0.36 at 5 ms).
//   - Solver Newton with elliptic friction cones: Newton converges in a few iterations on
//     the small contact problems of two feet, and elliptic cones are the exact Coulomb
//     cone (pyramids bias the tangential force, and could not separate the soft soles'
//     normal softness from their friction). Sparse Jacobians: about half the solver's cost
//     of dense ones at nv = 36 (the feet's contact rows touch the floating base and one leg),
//     and no slower for the rigid-sole robot.
//   - Contacts: only foot geoms and the ground take part (contype/conaffinity bits in
//     world.hpp); every other collision geom is kept for display with contype = conaffinity
//     = 0. Friction = RobotDescription::sole.friction on both foot and ground (MuJoCo uses
//     the larger of the two; the soft sole's pads have priority 1, so theirs). condim 3:
//     torsional friction emerges from the several contact points of a flat sole.
//   - njmax/nconmax are sized from the number of foot geoms (MuJoCo's memory grows with
//     njmax squared).
#include "softwalk/sim/world.hpp"

#include "softwalk/urdf_edit.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

namespace softwalk::sim {

std::string forceSensorName(const std::string& ft_frame) { return ft_frame + "_force"; }
std::string torqueSensorName(const std::string& ft_frame) { return ft_frame + "_torque"; }
std::string imuQuatSensorName(const std::string& imu_frame) { return imu_frame + "_quat"; }
std::string imuGyroSensorName(const std::string& imu_frame) { return imu_frame + "_gyro"; }
std::string imuAccelSensorName(const std::string& imu_frame) { return imu_frame + "_accel"; }

namespace {

/// Round-trip exact number formatting, so that the MJCF carries the URDF's values bit for bit.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string vec3(double x, double y, double z) { return num(x) + " " + num(y) + " " + num(z); }

/// Short formatting for messages.
std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

std::string xmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string poseAttributes(const urdf::Pose& p) {
  const auto& r = p.rotation;
  return "pos=\"" + vec3(p.position.x, p.position.y, p.position.z) + "\" quat=\"" + num(r.w) +
         " " + vec3(r.x, r.y, r.z) + "\"";
}

Eigen::Quaterniond toEigen(const urdf::Rotation& r) { return Eigen::Quaterniond(r.w, r.x, r.y, r.z); }

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = toEigen(p.rotation).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

std::string poseAttributes(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return "pos=\"" + vec3(t.translation().x(), t.translation().y(), t.translation().z()) +
         "\" quat=\"" + num(q.w()) + " " + vec3(q.x(), q.y(), q.z()) + "\"";
}

// ---- terrain: one emitter per TerrainKind ------------------------------------------------

struct TerrainXml {
  std::string asset;      ///< inside <asset>
  std::string worldbody;  ///< inside <worldbody>
  /// Contact points one foot geom may make with the terrain, per kind of foot geom.
  int max_contacts_per_box = 0;
  int max_contacts_per_sphere = 0;
};

std::string groundContactAttributes(double friction, double timeconst) {
  return "contype=\"" + std::to_string(kGroundContype) + "\" conaffinity=\"" +
         std::to_string(kGroundConaffinity) + "\" condim=\"3\" friction=\"" + num(friction) +
         " 0.005 0.0001\" solref=\"" + num(timeconst) + " 1\"";
}

bool hasPlank(TerrainKind k) { return k == TerrainKind::Plank || k == TerrainKind::PlankToGravel; }
bool hasGravel(TerrainKind k) { return k == TerrainKind::Gravel || k == TerrainKind::PlankToGravel; }

void validateTerrain(const WorldOptions& o) {
  if (!std::isfinite(o.flat.height_m))
    throw std::invalid_argument("world options: flat.height_m must be finite");
  if (hasPlank(o.terrain)) {
    const PlankOptions& p = o.plank;
    if (!(p.thickness_m > 0.0 && p.thickness_m < 0.5 && p.x_max_m > p.x_min_m && p.y_max_m > p.y_min_m))
      throw std::invalid_argument("world options: plank needs 0 < thickness_m < 0.5 m, x_max_m > "
                                  "x_min_m and y_max_m > y_min_m");
  }
  if (o.terrain == TerrainKind::PlankToGravel &&
      !(o.plank.x_max_m > o.gravel.x_min_m && o.plank.x_max_m < o.gravel.x_max_m))
    throw std::invalid_argument("world options: plank_to_gravel needs the plank's front end "
                                "(plank.x_max_m) inside the gravel patch's x range");
}

/// Floor (every kind), plank and gravel bed. The floor plane is the geom kGroundGeomName.
TerrainXml emitTerrain(const WorldOptions& o, const GravelField& gravel, double friction,
                       double timeconst) {
  TerrainXml t;
  t.asset =
      "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" rgb1=\".25 .3 .35\" "
      "rgb2=\".35 .4 .45\" width=\"256\" height=\"256\"/>\n"
      "    <material name=\"grid\" texture=\"grid\" texrepeat=\"40 40\"/>\n";
  // A plane collides over its whole extent whatever its size; the size is for display.
  t.worldbody = "    <geom name=\"" + std::string(kGroundGeomName) +
                "\" type=\"plane\" size=\"50 50 0.1\" pos=\"0 0 " + num(o.flat.height_m) +
                "\" material=\"grid\" " + groundContactAttributes(friction, timeconst) + "/>\n";
  t.max_contacts_per_box = 4;  // box-plane gives at most 4 points
  t.max_contacts_per_sphere = 1;
  if (hasPlank(o.terrain)) {
    const PlankOptions& p = o.plank;
    t.worldbody += "    <geom name=\"" + std::string(kPlankGeomName) + "\" type=\"box\" size=\"" +
                   vec3(0.5 * (p.x_max_m - p.x_min_m), 0.5 * (p.y_max_m - p.y_min_m), 0.5 * p.thickness_m) +
                   "\" pos=\"" +
                   vec3(0.5 * (p.x_max_m + p.x_min_m), 0.5 * (p.y_max_m + p.y_min_m),
                        o.flat.height_m + 0.5 * p.thickness_m) +
                   "\" rgba=\"0.6 0.45 0.3 1\" " + groundContactAttributes(friction, timeconst) + "/>\n";
    t.max_contacts_per_box += 8;  // box-box: up to 8
    t.max_contacts_per_sphere += 1;
  }
  if (hasGravel(o.terrain)) {
    const double top = *std::max_element(gravel.height_m.begin(), gravel.height_m.end());
    const double span_x = gravel.cell_x_m * (gravel.ncol - 1);
    const double span_y = gravel.cell_y_m * (gravel.nrow - 1);
    // Elevations (normalised to [0, 1], times size[2]) are filled by finishLoadedModel().
    t.asset += "    <hfield name=\"" + std::string(kGravelHfieldName) + "\" nrow=\"" +
               std::to_string(gravel.nrow) + "\" ncol=\"" + std::to_string(gravel.ncol) +
               "\" size=\"" + vec3(0.5 * span_x, 0.5 * span_y, std::max(top, 1e-4)) + " 0.01\"/>\n";
    t.worldbody += "    <geom name=\"" + std::string(kGravelGeomName) + "\" type=\"hfield\" hfield=\"" +
                   kGravelHfieldName + "\" pos=\"" +
                   vec3(gravel.x_min_m + 0.5 * span_x, gravel.y_min_m + 0.5 * span_y, o.flat.height_m) +
                   "\" rgba=\"0.55 0.52 0.48 1\" " + groundContactAttributes(friction, timeconst) + "/>\n";
    // Boxes: MuJoCo makes one contact per penetrated triangle prism, up to mjMAXCONPAIR
    // per pair. Spheres: installSphereHfieldCollision() makes one.
    t.max_contacts_per_box += mjMAXCONPAIR;
    t.max_contacts_per_sphere += 1;
  }
  return t;
}

// ---- robot ---------------------------------------------------------------------------

class RobotWriter {
 public:
  RobotWriter(const urdf::ModelInterface& model, const RobotDescription& desc,
              const WorldOptions& options, std::string urdf_name, double contact_timeconst)
      : model_(model),
        desc_(desc),
        options_(options),
        urdf_name_(std::move(urdf_name)),
        contact_timeconst_(contact_timeconst) {}

  void validateAndClassify() {
    const auto root = model_.getRoot();
    if (!root) throw std::invalid_argument(urdf_name_ + ": URDF has no root link");
    root_name_ = root->name;
    auto require_link = [&](const std::string& frame, const char* what) {
      if (frame.empty())
        throw std::invalid_argument(std::string("robot description: ") + what + " is empty");
      if (!model_.getLink(frame))
        throw std::invalid_argument(urdf_name_ + ": no link named \"" + frame + "\" (the " +
                                    what + " of the robot description)");
    };
    require_link(desc_.base_link, "base_link");
    require_link(desc_.imu_frame, "imu frame");
    for (Side s : kSides) {
      require_link(desc_.sole_frames[s], s == Side::Left ? "left sole frame" : "right sole frame");
      require_link(desc_.ft_sensor_frames[s],
                   s == Side::Left ? "left F/T sensor frame" : "right F/T sensor frame");
      // MuJoCo's force/torque sensor measures the interaction between the body carrying
      // the site and its parent, i.e. the load of that body's subtree. The F/T frame is
      // either the first link of the foot side (the sole in its subtree) or a frame fixed
      // on the foot. The sensor body is the F/T frame's link or its nearest ancestor
      // through fixed joints whose subtree holds the sole.
      const std::string& ft = desc_.ft_sensor_frames[s];
      std::string body = ft;
      Eigen::Isometry3d body_to_frame = Eigen::Isometry3d::Identity();
      while (!isInSubtree(desc_.sole_frames[s], body)) {
        const auto link = model_.getLink(body);
        const auto pj = link ? link->parent_joint : nullptr;
        if (!pj || pj->type != urdf::Joint::FIXED)
          throw std::invalid_argument(urdf_name_ + ": F/T sensor frame \"" + ft +
                                      "\" is neither above sole frame \"" + desc_.sole_frames[s] +
                                      "\" nor fixed to a link above it; the sensor must cut the "
                                      "leg between ankle and sole");
        body_to_frame = toIsometry(pj->parent_to_joint_origin_transform) * body_to_frame;
        body = pj->parent_link_name;
      }
      const auto k = static_cast<size_t>(index(s));
      sensor_body_[k] = body;
      sensor_site_pose_[k] = body_to_frame;
      collectSubtree(body, foot_links_[k]);
    }
    for (Side s : kSides)
      for (const auto& l : foot_links_[static_cast<size_t>(index(s))])
        if (foot_links_[static_cast<size_t>(index(other(s)))].count(l))
          throw std::invalid_argument(urdf_name_ + ": link \"" + l +
                                      "\" is below both F/T sensor frames");
    if (options_.sole == SoleKind::SoftPads) classifySoftSoles();
    for (const auto& [joint, servo] : desc_.servo_overrides) {
      (void)servo;
      const auto j = model_.getJoint(joint);
      if (!j || j->type == urdf::Joint::FIXED)
        throw std::invalid_argument("robot description: servo override for \"" + joint +
                                    "\", which is not an actuated joint of " + urdf_name_);
    }
  }

  std::string writeBodies(WorldModel& out) {
    std::string xml;
    writeLink(*model_.getRoot(), nullptr, 2, xml, out);
    for (Side s : kSides)
      if (foot_geoms_[static_cast<size_t>(index(s))] == 0)
        throw std::invalid_argument(urdf_name_ + ": the " + std::string(toString(s)) + " sole frame \"" +
                                  desc_.sole_frames[s] + "\" is not below F/T frame \"" +
                                  desc_.ft_sensor_frames[s] + "\": the foot cannot touch the ground");
    return xml;
  }

  std::string writeActuators(const WorldModel& out) const {
    std::string xml;
    for (const auto& j : out.joints) {
      const double kp = j.servo.kp_Nm_per_rad;
      // With ServoDamping::Joint the servo's kd is joint damping (writeJoint()).
      const double kd = options_.servo_damping == ServoDamping::Actuator ? j.servo.kd_Nms_per_rad : 0.0;
      xml += "    <general name=\"" + xmlEscape(j.name) + "\" joint=\"" + xmlEscape(j.name) +
             "\" gaintype=\"fixed\" gainprm=\"" + num(kp) + "\" biastype=\"affine\" biasprm=\"0 " +
             num(-kp) + " " + num(-kd) + "\" ctrllimited=\"false\"";
      if (j.effort_limit_Nm > 0.0)
        xml += " forcelimited=\"true\" forcerange=\"" + num(-j.effort_limit_Nm) + " " +
               num(j.effort_limit_Nm) + "\"";
      else
        xml += " forcelimited=\"false\"";
      xml += "/>\n";
    }
    return xml;
  }

  int footGeomCount() const { return foot_geoms_[0] + foot_geoms_[1]; }
  int footBoxCount() const { return foot_boxes_; }
  const std::vector<SolePad>& pads(Side s) const { return pads_[static_cast<size_t>(index(s))]; }
  int limitedJointCount() const { return limited_joints_; }
  const std::string& rootName() const { return root_name_; }
  const std::string& sensorBody(Side s) const { return sensor_body_[static_cast<size_t>(index(s))]; }
  double subtreeMass(const std::string& link) const {
    double m = 0.0;
    std::set<std::string> links;
    collectSubtree(link, links);
    for (const auto& l : links) {
      const auto lk = model_.getLink(l);
      if (lk && lk->inertial) m += lk->inertial->mass;
    }
    return m;
  }

 private:
  bool isInSubtree(const std::string& link, const std::string& ancestor) const {
    for (auto l = model_.getLink(link); l; l = l->getParent())
      if (l->name == ancestor) return true;
    return false;
  }

  void collectSubtree(const std::string& link, std::set<std::string>& out) const {
    out.insert(link);
    const auto l = model_.getLink(link);
    if (!l) return;
    for (const auto& c : l->child_links)
      if (c) collectSubtree(c->name, out);
  }

  /// SoleKind::SoftPads: the pad layout of each sole.
  void classifySoftSoles() {
    for (Side s : kSides) pads_[static_cast<size_t>(index(s))] = layoutSolePads(desc_.sole, options_.soft_sole);
  }

  /// Pad geoms on a sole frame's body (SoleKind::SoftPads): spheres fixed to the sole, no
  /// mass, no DOF; their contacts are the calibrated springs and dampers. The solref written
  /// here assumes a unit inverse weight; finishLoadedModel() sets the calibrated one from the
  /// compiled model. Priority 1 (terrain: 0) makes the pad's contact parameters the pair's.
  void writePads(Side s, const std::string& ind, std::string& xml) {
    const auto k = static_cast<size_t>(index(s));
    const SoftSoleOptions& so = options_.soft_sole;
    const double r = so.pad_radius_m;
    const double h = so.thickness_m;
    const double d = so.contact_impedance;
    const std::string& sole = desc_.sole_frames[s];
    int n = 0;
    for (SolePad& p : pads_[k]) {
      p.geom = sole + "_pad" + std::to_string(n++);
      const PadContactParameters c = padContactParameters(p.stiffness_N_per_m, p.damping_Ns_per_m, d, 1.0);
      // Unloaded, the sphere's lowest point is h below the sole frame.
      xml += ind + "<geom name=\"" + xmlEscape(p.geom) + "\" type=\"sphere\" size=\"" + num(r) +
             "\" pos=\"" + vec3(p.x_m, p.y_m, -(h - r)) + "\" contype=\"" + std::to_string(kFootContype) +
             "\" conaffinity=\"" + std::to_string(kFootConaffinity) + "\" condim=\"3\" priority=\"1\" friction=\"" +
             num(desc_.sole.friction) + " 0.005 0.0001\" solref=\"" + num(c.solref[0]) + " " +
             num(c.solref[1]) + "\" solimp=\"" + num(d) + " " + num(d) +
             " 0.001 0.5 2\" user=\"1 " + num(so.friction_stiction_speed_mps) + " " + num(so.friction_timeconst_s) + " " +
             num(p.stiffness_N_per_m) + "\" rgba=\"0.2 0.6 0.3 1\"/>\n";
      ++foot_geoms_[k];
    }
  }

  /// SoleKind::RigidFootBox: a box of the sole rectangle, kRigidSoleThickness_m thick, on
  /// the sole frame's body with its bottom face on the sole frame (the contact surface).
  void writeSoleBox(Side s, const std::string& ind, std::string& xml) {
    const auto k = static_cast<size_t>(index(s));
    const double t = kRigidSoleThickness_m;
    xml += ind + "<geom name=\"" + xmlEscape(desc_.sole_frames[s]) + "_sole\" type=\"box\" size=\"" +
           vec3(desc_.sole.half_length_m, desc_.sole.half_width_m, 0.5 * t) + "\" pos=\"" +
           vec3(0.0, 0.0, 0.5 * t) + "\" contype=\"" + std::to_string(kFootContype) + "\" conaffinity=\"" +
           std::to_string(kFootConaffinity) + "\" condim=\"3\" friction=\"" + num(desc_.sole.friction) +
           " 0.005 0.0001\" solref=\"" + num(contact_timeconst_) + " 1\" rgba=\"0.8 0.3 0.3 1\"/>\n";
    ++foot_geoms_[k];
    ++foot_boxes_;
  }

  bool isDisplacedSensorFrame(const std::string& link) const {
    for (size_t k = 0; k < 2; ++k)
      if (link == desc_.ft_sensor_frames[kSides[k]] && sensor_body_[k] != link) return true;
    return false;
  }

  void writeLink(const urdf::Link& link, const urdf::Joint* parent_joint, int depth,
                 std::string& xml, WorldModel& out) {
    const std::string ind(static_cast<size_t>(2 * depth), ' ');
    const std::string name = xmlEscape(link.name);
    xml += ind + "<body name=\"" + name + "\"";
    if (parent_joint) xml += " " + poseAttributes(parent_joint->parent_to_joint_origin_transform);
    xml += ">\n";
    out.frames.push_back(link.name);

    if (!parent_joint) {
      xml += ind + "  <freejoint name=\"" + name + "_free\"/>\n";
    } else {
      writeJoint(*parent_joint, ind + "  ", xml, out);
    }

    if (link.inertial && link.inertial->mass > 0.0) {
      const auto& in = *link.inertial;
      out.total_mass_kg += in.mass;
      Eigen::Matrix3d inertia_com;
      inertia_com << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      // URDF gives the tensor in the inertial frame; MJCF fullinertia is in the body frame.
      const Eigen::Matrix3d r = toEigen(in.origin.rotation).toRotationMatrix();
      const Eigen::Matrix3d i_body = r * inertia_com * r.transpose();
      const double mass = in.mass;
      const Eigen::Vector3d com(in.origin.position.x, in.origin.position.y, in.origin.position.z);
      xml += ind + "  <inertial pos=\"" + vec3(com.x(), com.y(), com.z()) +
             "\" mass=\"" + num(mass) + "\" fullinertia=\"" +
             vec3(i_body(0, 0), i_body(1, 1), i_body(2, 2)) + " " +
             vec3(i_body(0, 1), i_body(0, 2), i_body(1, 2)) + "\"/>\n";
    }

    // Every link frame as a site: sensors attach to sites, and the HAL finds frames by name.
    // (An F/T frame fixed on the foot sits on the sensor body instead, see below.)
    if (!isDisplacedSensorFrame(link.name))
      xml += ind + "  <site name=\"" + name + "\" size=\"0.005\" rgba=\"1 0.5 0 0.5\"/>\n";
    for (size_t k = 0; k < 2; ++k)
      if (link.name == sensor_body_[k] && sensor_body_[k] != desc_.ft_sensor_frames[kSides[k]])
        xml += ind + "  <site name=\"" + xmlEscape(desc_.ft_sensor_frames[kSides[k]]) + "\" " +
               poseAttributes(sensor_site_pose_[k]) + " size=\"0.005\" rgba=\"1 0.5 0 0.5\"/>\n";

    int geom_index = 0;
    for (const auto& col : link.collision_array) {
      if (!col || !col->geometry) continue;
      std::string type_and_size;
      switch (col->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& b = dynamic_cast<const urdf::Box&>(*col->geometry);
          type_and_size = "type=\"box\" size=\"" + vec3(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2) + "\"";
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& s = dynamic_cast<const urdf::Sphere&>(*col->geometry);
          type_and_size = "type=\"sphere\" size=\"" + num(s.radius) + "\"";
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = dynamic_cast<const urdf::Cylinder&>(*col->geometry);
          type_and_size = "type=\"cylinder\" size=\"" + num(c.radius) + " " + num(c.length / 2) + "\"";
          break;
        }
        default:
          continue;  // meshes need files and never touch the ground here: not simulated
      }
      // Display only: the feet touch the ground through the sole built from the robot
      // description's sole rectangle (a box or the pads on the sole frame), whatever the
      // URDF's foot collisions are (a box, four spheres, meshes).
      xml += ind + "  <geom name=\"" + name + "_collision" + std::to_string(geom_index++) + "\" " +
             type_and_size + " " + poseAttributes(col->origin) +
             " contype=\"0\" conaffinity=\"0\" group=\"1\" rgba=\"0.7 0.7 0.75 1\"/>\n";
    }

    for (Side s : kSides) {
      if (link.name != desc_.sole_frames[s]) continue;
      if (options_.sole == SoleKind::SoftPads) writePads(s, ind + "  ", xml);
      else writeSoleBox(s, ind + "  ", xml);
    }

    for (const auto& cj : link.child_joints) {
      const auto child = model_.getLink(cj->child_link_name);
      writeLink(*child, cj.get(), depth + 1, xml, out);
    }
    xml += ind + "</body>\n";
  }

  void writeJoint(const urdf::Joint& j, const std::string& ind, std::string& xml, WorldModel& out) {
    const char* type = nullptr;
    switch (j.type) {
      case urdf::Joint::FIXED: return;  // welded body, no DOF
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: type = "hinge"; break;
      case urdf::Joint::PRISMATIC: type = "slide"; break;
      default:
        throw std::invalid_argument(urdf_name_ + ": joint \"" + j.name +
                                    "\" is floating or planar; only fixed, revolute, continuous "
                                    "and prismatic joints are supported below the root");
    }
    Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (axis.norm() < 1e-9)
      throw std::invalid_argument(urdf_name_ + ": joint \"" + j.name + "\" has a zero axis");
    axis.normalize();

    ActuatedJoint a;
    a.name = j.name;
    a.servo = desc_.servoFor(j.name);
    a.servo.kp_Nm_per_rad *= options_.plant.servo_stiffness_scale;
    a.servo.kd_Nms_per_rad *= options_.plant.servo_damping_scale;
    if (!(a.servo.kp_Nm_per_rad > 0.0))
      throw std::invalid_argument("robot description: servo kp of joint \"" + j.name +
                                  "\" must be > 0 (position servo)");
    if (j.limits) {
      a.effort_limit_Nm = j.limits->effort;
      a.velocity_limit_radps = j.limits->velocity;
      if (j.type != urdf::Joint::CONTINUOUS) {
        if (!(j.limits->lower < j.limits->upper))
          throw std::invalid_argument(urdf_name_ + ": joint \"" + j.name +
                                      "\" has lower limit >= upper limit");
        a.position_limited = true;
        a.lower_rad = j.limits->lower;
        a.upper_rad = j.limits->upper;
      }
    }
    for (const auto& [name, value] : desc_.half_sitting)
      if (name == j.name) a.reference_rad = value;
    if (a.position_limited) a.reference_rad = std::clamp(a.reference_rad, a.lower_rad, a.upper_rad);
    xml += ind + "<joint name=\"" + xmlEscape(j.name) + "\" type=\"" + type + "\" axis=\"" +
           vec3(axis.x(), axis.y(), axis.z()) + "\" armature=\"" + num(a.servo.armature_kgm2) +
           "\" damping=\"" +
           num(a.servo.damping_Nms_per_rad +
               (options_.servo_damping == ServoDamping::Joint ? a.servo.kd_Nms_per_rad : 0.0)) +
           "\"";
    if (a.position_limited) {
      // Mechanical stops: MuJoCo joint-limit constraints.
      xml += " limited=\"true\" range=\"" + num(a.lower_rad) + " " + num(a.upper_rad) + "\"";
      ++limited_joints_;
    } else {
      xml += " limited=\"false\"";
    }
    xml += "/>\n";
    out.joints.push_back(std::move(a));
  }

  const urdf::ModelInterface& model_;
  const RobotDescription& desc_;
  const WorldOptions& options_;
  std::string urdf_name_;
  double contact_timeconst_;
  std::string root_name_;
  std::array<std::set<std::string>, 2> foot_links_;
  std::array<std::string, 2> sensor_body_;
  std::array<Eigen::Isometry3d, 2> sensor_site_pose_{
      {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}};
  std::array<int, 2> foot_geoms_{{0, 0}};
  int foot_boxes_ = 0;
  int limited_joints_ = 0;
  std::array<std::vector<SolePad>, 2> pads_;
};

/// PlantOptions on the parsed URDF: masses, inertias and centres of mass of the simulated
/// robot only (the controller parses its own copy of the file).
void applyPlantToLinks(urdf::ModelInterface& model, const PlantOptions& plant, const std::string& urdf_name) {
  auto link_named = [&](const std::string& name, const char* key) {
    const auto it = model.links_.find(name);
    if (it == model.links_.end() || !it->second)
      throw std::invalid_argument("plant." + std::string(key) + ": no link named \"" + name + "\" in " + urdf_name);
    if (!it->second->inertial)
      throw std::invalid_argument("plant." + std::string(key) + ": link \"" + name + "\" of " + urdf_name +
                                  " has no <inertial>");
    return it->second;
  };
  std::map<std::string, double> scale;
  for (const auto& [name, f] : plant.link_mass_scale) {
    link_named(name, "link_mass_scale");
    scale[name] = f;
  }
  applyLinkComOffsets(model, plant.com_offset_m, "plant.com_offset_m");
  for (auto& [name, link] : model.links_) {
    if (!link || !link->inertial) continue;
    const auto it = scale.find(name);
    const double f = plant.mass_scale * (it == scale.end() ? 1.0 : it->second);
    urdf::Inertial& in = *link->inertial;
    in.mass *= f;
    in.ixx *= f;
    in.iyy *= f;
    in.izz *= f;
    in.ixy *= f;
    in.ixz *= f;
    in.iyz *= f;
  }
}

void validateOptions(const WorldOptions& o) {
  if (!(o.timestep_s > 0.0 && o.timestep_s <= 0.01))
    throw std::invalid_argument("world options: timestep_s must be in (0, 0.01] s, got " +
                                num(o.timestep_s));
  if (!(o.gravity_mps2 >= 0.0 && o.gravity_mps2 < 100.0))
    throw std::invalid_argument("world options: gravity_mps2 must be in [0, 100), got " +
                                num(o.gravity_mps2));
  if (!(o.rigid_contact_timeconst_s > 0.0))
    throw std::invalid_argument("world options: rigid_contact_timeconst_s must be > 0");
  if (o.solver_iterations < 1 || o.solver_iterations > 1000)
    throw std::invalid_argument("world options: solver_iterations must be in [1, 1000]");
  if (!(o.solver_tolerance > 0.0 && o.solver_tolerance <= 1e-3))
    throw std::invalid_argument("world options: solver_tolerance must be in (0, 1e-3], got " + num(o.solver_tolerance));
}

/// Semi-implicit Euler stability of the servos (Integrator::Euler), on the compiled model at
/// the reference posture (half-sitting). MuJoCo's Euler step treats joint damping implicitly
/// but actuator forces explicitly, so each servo's kp and kd are explicit. For
/// m q'' = -kp q - kd q' stepped with step h, stability needs 2 b + a < 4 with b = kd h / m,
/// a = kp h^2 / m; for the robot, 1/m generalises to the joint block of the free-floating
/// robot's inverse mass matrix (the base free, no contact: contacts only add constraint), i.e.
/// b and a become the largest eigenvalues of h Kd^1/2 M^-1 Kd^1/2 and h^2 Kp^1/2 M^-1 Kp^1/2.
/// Required: 2 b + a <= kEulerServoLimit = 3, a quarter below the boundary. (HRP-4: 0.93 at
/// 1 ms, 2.37 at 2.5 ms, the same within 1 % from straight legs to a deep squat; the spectral
/// radius of the linearised step is then 0.94: docs/simulation.md.) A bound on the armature
/// alone (m >= armature) ignores the links: 2.75 on the hips at 2.5 ms.
void checkEulerStability(const WorldModel& world, const mjModel* model) {
  if (world.options.integrator != Integrator::Euler || world.joints.empty()) return;
  std::unique_ptr<mjData, void (*)(mjData*)> data(mj_makeData(model), mj_deleteData);
  if (!data) throw std::runtime_error("world: mj_makeData failed");
  mjData* d = data.get();
  mju_copy(d->qpos, model->qpos0, model->nq);
  const auto n = static_cast<Eigen::Index>(world.joints.size());
  std::vector<int> dof(world.joints.size());
  for (size_t a = 0; a < world.joints.size(); ++a) {
    const int j = model->actuator_trnid[2 * a];
    d->qpos[model->jnt_qposadr[j]] = world.joints[a].reference_rad;
    dof[a] = model->jnt_dofadr[j];
  }
  mj_kinematics(model, d);
  mj_comPos(model, d);
  mj_crb(model, d);
  mj_factorM(model, d);
  Eigen::MatrixXd minv(n, n);
  std::vector<mjtNum> unit(static_cast<size_t>(model->nv), 0.0), column(static_cast<size_t>(model->nv));
  for (Eigen::Index c = 0; c < n; ++c) {
    unit[static_cast<size_t>(dof[static_cast<size_t>(c)])] = 1.0;
    mj_solveM(model, d, column.data(), unit.data(), 1);
    unit[static_cast<size_t>(dof[static_cast<size_t>(c)])] = 0.0;
    for (Eigen::Index r = 0; r < n; ++r) minv(r, c) = column[static_cast<size_t>(dof[static_cast<size_t>(r)])];
  }
  const double h = world.options.timestep_s;
  Eigen::VectorXd sqrt_kd(n), sqrt_kp(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    // Joint damping (ServoDamping::Joint) is implicit: only the actuator's kd counts.
    const double kd = world.options.servo_damping == ServoDamping::Actuator
                          ? world.joints[static_cast<size_t>(i)].servo.kd_Nms_per_rad
                          : 0.0;
    sqrt_kd[i] = std::sqrt(std::max(0.0, kd));
    sqrt_kp[i] = std::sqrt(std::max(0.0, world.joints[static_cast<size_t>(i)].servo.kp_Nm_per_rad));
  }
  const Eigen::MatrixXd sym = 0.5 * (minv + minv.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eb(h * sqrt_kd.asDiagonal() * sym * sqrt_kd.asDiagonal());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ea(h * h * sqrt_kp.asDiagonal() * sym * sqrt_kp.asDiagonal());
  const double b = eb.eigenvalues().maxCoeff();
  const double a = ea.eigenvalues().maxCoeff();
  constexpr double kEulerServoLimit = 3.0;
  if (2.0 * b + a <= kEulerServoLimit) return;
  // Name the joint that dominates the critical mode.
  Eigen::Index worst = 0;
  if (2.0 * b >= a)
    eb.eigenvectors().col(n - 1).cwiseAbs().maxCoeff(&worst);
  else
    ea.eigenvectors().col(n - 1).cwiseAbs().maxCoeff(&worst);
  const ActuatedJoint& j = world.joints[static_cast<size_t>(worst)];
  throw std::runtime_error(
      "robot description: Euler unstable at a " + fmt(h) + " s step: 2 b + a = " + fmt(2.0 * b + a) +
      " > " + fmt(kEulerServoLimit) + ", mostly joint \"" + j.name + "\" (kp " + fmt(j.servo.kp_Nm_per_rad) + ", kd " +
      fmt(j.servo.kd_Nms_per_rad) + ", armature " + fmt(j.servo.armature_kgm2) +
      "; b, a: largest eigenvalues of h Kd^1/2 M^-1 Kd^1/2 and h^2 Kp^1/2 M^-1 Kp^1/2 at half-sitting); "
      "raise the armature, lower the gains or the step, or use Integrator::Implicit");
}

}  // namespace

WorldModel buildWorldFromUrdfString(const std::string& urdf_xml, const std::string& urdf_name,
                                    const RobotDescription& description, const WorldOptions& world_options) {
  validateOptions(world_options);
  validateTerrain(world_options);
  if (!(description.sole.friction > 0.0))
    throw std::invalid_argument("robot description: sole.friction must be > 0");
  const auto model = urdf::parseURDF(urdf_xml);
  if (!model) throw std::invalid_argument(urdf_name + ": not a valid URDF (urdfdom rejected it)");
  // The plant's departures from the description (PlantOptions): the model's links here, the
  // sole material and friction in these copies, the servo gains in writeJoint().
  const PlantOptions& plant = world_options.plant;
  applyLinkComOffsets(*model, description.link_com_offset_m, "robot_com_offset_m");
  addFixedFrames(*model, description.fixed_frames, "robot description frames");
  applyPlantToLinks(*model, plant, urdf_name);
  RobotDescription desc = description;
  desc.sole.friction *= plant.friction_scale;
  WorldOptions options = world_options;
  options.soft_sole.young_modulus_Pa *= plant.sole_stiffness_scale;

  // MuJoCo requires solref time constants of at least two steps to stay stable.
  const double timeconst = std::max(options.rigid_contact_timeconst_s, 2.0 * options.timestep_s);

  RobotWriter writer(*model, desc, options, urdf_name, timeconst);
  writer.validateAndClassify();

  WorldModel out;
  out.options = options;
  out.root_body = writer.rootName();
  const std::string bodies = writer.writeBodies(out);
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    out.ft_sensor_body[k] = writer.sensorBody(s);
    out.mass_below_ft_kg[k] = writer.subtreeMass(out.ft_sensor_body[k]);
  }
  if (options.sole == SoleKind::SoftPads)
    for (Side s : kSides) {
      const auto k = static_cast<size_t>(index(s));
      out.sole_pads[k] = writer.pads(s);
      out.sole_model[k] = computeSoleModel(desc.sole, options.soft_sole, out.sole_pads[k]);
      out.sole_thickness_m[k] = options.soft_sole.thickness_m;
    }
  if (hasGravel(options.terrain)) {
    out.gravel = generateGravel(options.gravel);
    if (options.terrain == TerrainKind::PlankToGravel)
      // Under the board the bed is the floor (the board covers it): no stone pokes through.
      for (int row = 0; row < out.gravel.nrow; ++row)
        for (int col = 0; col < out.gravel.ncol; ++col)
          if (out.gravel.x_min_m + col * out.gravel.cell_x_m < options.plank.x_max_m)
            out.gravel.height_m[static_cast<size_t>(row) * static_cast<size_t>(out.gravel.ncol) +
                                static_cast<size_t>(col)] = 0.0;
  }
  const TerrainXml terrain = emitTerrain(options, out.gravel, desc.sole.friction, timeconst);

  // Contacts: every foot geom at its worst against the terrain (boxes: the rigid foot,
  // spheres: the pads), both feet down.
  const int foot_spheres = writer.footGeomCount() - writer.footBoxCount();
  out.nconmax = std::max(16, writer.footBoxCount() * terrain.max_contacts_per_box +
                                 foot_spheres * terrain.max_contacts_per_sphere);
  // Elliptic cone, condim 3: 3 rows per contact; one row per active joint limit; margin.
  out.njmax = 3 * out.nconmax + writer.limitedJointCount() + 32;

  std::ostringstream x;
  x << "<mujoco model=\"" << xmlEscape(desc.name.empty() ? "robot" : desc.name) << "\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" fusestatic=\"false\" "
       "discardvisual=\"false\"/>\n"
    << "  <option timestep=\"" << num(options.timestep_s) << "\" gravity=\"0 0 "
    << num(-options.gravity_mps2)
    << "\" integrator=\""
    << (options.integrator == Integrator::Euler ? "Euler" : "implicit") << "\" solver=\"Newton\" cone=\"elliptic\" jacobian=\"sparse\" iterations=\""
    << options.solver_iterations << "\" tolerance=\"" << num(options.solver_tolerance) << "\"/>\n"
    << "  <size njmax=\"" << out.njmax << "\" nconmax=\"" << out.nconmax << "\""
    << (options.sole == SoleKind::SoftPads ? " nuser_geom=\"" + std::to_string(kPadUserFields) + "\"" : "")
    << "/>\n"
    << "  <visual><global offwidth=\"1280\" offheight=\"720\"/></visual>\n"
    << "  <default><geom contype=\"0\" conaffinity=\"0\"/></default>\n"
    << "  <asset>\n"
    << terrain.asset << "  </asset>\n"
    << "  <worldbody>\n"
    << "    <light name=\"sun\" directional=\"true\" pos=\"0 0 5\" dir=\"0 0.3 -1\"/>\n"
    << terrain.worldbody << bodies << "  </worldbody>\n"
    << "  <actuator>\n"
    << writer.writeActuators(out) << "  </actuator>\n"
    << "  <sensor>\n";
  for (Side s : kSides) {
    const std::string ft = xmlEscape(desc.ft_sensor_frames[s]);
    x << "    <force name=\"" << xmlEscape(forceSensorName(desc.ft_sensor_frames[s]))
      << "\" site=\"" << ft << "\"/>\n"
      << "    <torque name=\"" << xmlEscape(torqueSensorName(desc.ft_sensor_frames[s]))
      << "\" site=\"" << ft << "\"/>\n";
  }
  const std::string imu = xmlEscape(desc.imu_frame);
  x << "    <framequat name=\"" << xmlEscape(imuQuatSensorName(desc.imu_frame))
    << "\" objtype=\"site\" objname=\"" << imu << "\"/>\n"
    << "    <gyro name=\"" << xmlEscape(imuGyroSensorName(desc.imu_frame)) << "\" site=\"" << imu
    << "\"/>\n"
    << "    <accelerometer name=\"" << xmlEscape(imuAccelSensorName(desc.imu_frame))
    << "\" site=\"" << imu << "\"/>\n"
    << "    <subtreecom name=\"" << kComPosSensorName << "\" body=\"" << xmlEscape(out.root_body)
    << "\"/>\n"
    << "    <subtreelinvel name=\"" << kComVelSensorName << "\" body=\""
    << xmlEscape(out.root_body) << "\"/>\n"
    << "  </sensor>\n"
    << "</mujoco>\n";
  out.mjcf = x.str();
  return out;
}

void finishLoadedModel(const WorldModel& world, mjModel* model) {
  if (!model) throw std::runtime_error("world: no model to finish");
  if (model->nu != static_cast<int>(world.joints.size()))
    throw std::runtime_error("world: loaded model has " + std::to_string(model->nu) +
                             " actuators, the world describes " + std::to_string(world.joints.size()));
  for (size_t a = 0; a < world.joints.size(); ++a) {
    const char* name = mj_id2name(model, mjOBJ_ACTUATOR, static_cast<int>(a));
    const int joint = mj_name2id(model, mjOBJ_JOINT, world.joints[a].name.c_str());
    if (!name || world.joints[a].name != name || joint < 0 ||
        model->actuator_trnid[2 * a] != joint)
      throw std::runtime_error("world: actuator " + std::to_string(a) + " of the loaded model is not the servo of joint \"" +
                               world.joints[a].name + "\"");
  }
  if (mj_name2id(model, mjOBJ_GEOM, kGroundGeomName) < 0)
    throw std::runtime_error("world: loaded model has no ground geom");
  checkEulerStability(world, model);
  // Soft-sole pads: the contact parameters that make each pad's contact its spring and
  // damper need MuJoCo's inverse weight of the pad's body, known only once compiled (the
  // terrain is static: its bodies' inverse weight is zero).
  for (Side s : kSides)
    for (const SolePad& p : world.sole_pads[static_cast<size_t>(index(s))]) {
      const int g = mj_name2id(model, mjOBJ_GEOM, p.geom.c_str());
      if (g < 0) throw std::runtime_error("world: loaded model lacks soft-sole pad \"" + p.geom + "\"");
      const double inverse_weight = model->body_invweight0[2 * model->geom_bodyid[g]];
      const PadContactParameters c = padContactParameters(p.stiffness_N_per_m, p.damping_Ns_per_m,
                                                          world.options.soft_sole.contact_impedance,
                                                          inverse_weight);
      model->geom_solref[mjNREF * g] = c.solref[0];
      model->geom_solref[mjNREF * g + 1] = c.solref[1];
      if (model->geom_solimp[mjNIMP * g] != c.impedance || model->geom_solimp[mjNIMP * g + 1] != c.impedance ||
          model->geom_priority[g] <= 0)
        throw std::runtime_error("world: soft-sole pad \"" + p.geom + "\" has not the impedance or "
                                 "priority the world wrote");
    }
  if (world.options.sole == SoleKind::SoftPads) installSoftPadFriction();
  if (hasGravel(world.options.terrain)) {
    installSphereHfieldCollision();
    // MuJoCo 2.2 reads no elevations from XML: fill the height field here, normalised to
    // [0, 1] of its size[2] (the bed's highest point above the geom, which is on the floor).
    const int h = mj_name2id(model, mjOBJ_HFIELD, kGravelHfieldName);
    const GravelField& g = world.gravel;
    if (h < 0 || model->hfield_nrow[h] != g.nrow || model->hfield_ncol[h] != g.ncol)
      throw std::runtime_error("world: loaded model's gravel height field does not match the world's");
    const double top = model->hfield_size[4 * h + 2];
    float* data = model->hfield_data + model->hfield_adr[h];
    for (size_t i = 0; i < g.height_m.size(); ++i) data[i] = static_cast<float>(g.height_m[i] / top);
  }
}

double groundHeightAt(const WorldModel& world, double x_world, double y_world) {
  const WorldOptions& o = world.options;
  double z = o.flat.height_m;
  if (hasPlank(o.terrain)) {
    const PlankOptions& p = o.plank;
    if (x_world >= p.x_min_m && x_world <= p.x_max_m && y_world >= p.y_min_m && y_world <= p.y_max_m)
      z = std::max(z, o.flat.height_m + p.thickness_m);
  }
  if (hasGravel(o.terrain)) {
    const double g = world.gravel.heightAt(x_world, y_world);
    // (MuJoCo holds the elevations as float: a few nm of rounding.)
    if (std::isfinite(g)) z = std::max(z, o.flat.height_m + g);
  }
  return z;
}

WorldModel buildWorld(const RobotDescription& desc, const WorldOptions& options) {
  std::ifstream in(desc.urdf_path);
  if (!in)
    throw std::runtime_error("robot description: cannot read URDF \"" + desc.urdf_path + "\"");
  std::stringstream ss;
  ss << in.rdbuf();
  return buildWorldFromUrdfString(ss.str(), desc.urdf_path, desc, options);
}

}  // namespace softwalk::sim
