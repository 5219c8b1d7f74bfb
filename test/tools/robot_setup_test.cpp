// softwalk-robot-setup (tools/robot_setup): what it finds on HRP-4 and the G1, that its
// half-sitting is what it claims (checked with the project's own forward kinematics on the
// file as the robot loader reads it), its servo gains against HRP-4's hand-written ones, and
// its errors on URDFs it cannot use.
#include "robot_setup.hpp"

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace softwalk::setup {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

const std::string kConfig = SOFTWALK_CONFIG_DIR;
const std::string kHrp4Urdf = kConfig + "/robots/hrp4/hrp4.urdf";

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/robot_setup_test-XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }

 private:
  std::string path_;
};

/// Writes the YAML, loads it with the project's loader and checks the half-sitting with
/// forward kinematics: soles level and unyawed, at one height, the COM above their middle.
struct PostureCheck {
  double sole_tilt_rad = 1.0;
  double sole_height_diff_m = 1.0;
  double com_x_offset_m = 1.0;
  double com_height_m = 0.0;
  RobotDescription robot;
  std::vector<double> q;
};

PostureCheck checkPosture(const RobotProposal& p, const TempDir& dir) {
  const std::string out = dir.file("robot.yaml");
  std::ofstream(out) << robotYaml(p, out);
  PostureCheck c;
  c.robot = loadRobotDescription(out);
  const KinematicModel m = KinematicModel::fromRobot(c.robot);
  KinematicData d(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.numJoints());
  for (const auto& [name, v] : c.robot.half_sitting) {
    const int j = m.jointIndex(name);
    EXPECT_GE(j, 0) << name;
    if (j >= 0) q[j] = v;
  }
  EXPECT_TRUE(forwardKinematics(m, d, Eigen::Isometry3d::Identity(), q));
  const int l = m.frameIndex(c.robot.sole_frames.left), r = m.frameIndex(c.robot.sole_frames.right);
  EXPECT_GE(l, 0);
  EXPECT_GE(r, 0);
  c.sole_tilt_rad = 0.0;
  for (int f : {l, r})
    c.sole_tilt_rad = std::max(c.sole_tilt_rad, Eigen::AngleAxisd(framePose(d, f).linear()).angle());
  const Eigen::Vector3d pl = framePose(d, l).translation(), pr = framePose(d, r).translation();
  c.sole_height_diff_m = std::abs(pl.z() - pr.z());
  c.com_x_offset_m = std::abs(centerOfMass(d).x() - 0.5 * (pl.x() + pr.x()));
  c.com_height_m = centerOfMass(d).z() - 0.5 * (pl.z() + pr.z());
  c.q.assign(q.data(), q.data() + q.size());
  return c;
}

double halfSitting(const RobotDescription& r, const std::string& joint) {
  for (const auto& [name, v] : r.half_sitting)
    if (name == joint) return v;
  return 0.0;
}

// ---- HRP-4 ---------------------------------------------------------------------------------

TEST(RobotSetupHrp4, FindsTheStructureAndFramesOfTheHandWrittenFile) {
  SetupOptions o;
  o.urdf_path = kHrp4Urdf;
  const RobotProposal p = proposeRobot(o);
  const RobotDescription hand = loadRobotDescription(kConfig + "/robots/hrp4/robot.yaml");
  EXPECT_EQ(p.base_link, "body");
  EXPECT_EQ(p.base_link, hand.base_link);
  EXPECT_EQ(p.leg_joints[0], hand.leg_joints[0]);
  EXPECT_EQ(p.leg_joints[1], hand.leg_joints[1]);
  // The URDF's own links, not offsets.
  EXPECT_EQ(p.sole[0].link, "l_sole");
  EXPECT_EQ(p.sole[1].link, "r_sole");
  EXPECT_FALSE(p.sole[0].offset);
  EXPECT_EQ(p.ft_sensor[0].link, "l_ankle_ft");
  EXPECT_EQ(p.ft_sensor[1].link, "r_ankle_ft");
  EXPECT_FALSE(p.ft_sensor[1].offset);
  EXPECT_EQ(p.imu.link, "imu");
  EXPECT_FALSE(p.imu.offset);
  EXPECT_EQ(p.torso.link, "torso");
  EXPECT_TRUE(p.torso.guess.empty());
  // The foot box's bottom face is HRP-4's sole rectangle.
  EXPECT_NEAR(p.sole_half_length_m, hand.sole.half_length_m, 1e-6);
  EXPECT_NEAR(p.sole_half_width_m, hand.sole.half_width_m, 1e-6);
  EXPECT_EQ(p.foot_link[0], "L_FOOT_LINK");
  // HRP-4's URDF is clean: every inertia is a box that meets the triangle inequality.
  EXPECT_TRUE(p.inertia_issues.empty()) << p.inertia_issues.front().link << ": " << p.inertia_issues.front().problem;
}

TEST(RobotSetupHrp4, HalfSittingIsLevelWithTheComAboveTheSolesAndTheChosenKnee) {
  for (double knee : {40.0, 25.0}) {
    SetupOptions o;
    o.urdf_path = kHrp4Urdf;
    o.knee_deg = knee;
    const RobotProposal p = proposeRobot(o);
    TempDir dir;
    const PostureCheck c = checkPosture(p, dir);
    EXPECT_LT(c.sole_tilt_rad, 1e-6) << knee;
    EXPECT_LT(c.sole_height_diff_m, 1e-6) << knee;
    EXPECT_LT(c.com_x_offset_m, 1e-3) << knee;
    EXPECT_NEAR(halfSitting(c.robot, "L_KNEE_P"), knee * kPi / 180.0, 1e-7);
    EXPECT_NEAR(halfSitting(c.robot, "R_KNEE_P"), knee * kPi / 180.0, 1e-7);
    // Sagittal pitches sum to zero for level soles (hip + knee + ankle pitch, parallel axes).
    EXPECT_NEAR(halfSitting(c.robot, "L_HIP_P") + halfSitting(c.robot, "L_KNEE_P") + halfSitting(c.robot, "L_ANKLE_P"),
                0.0, 1e-6);
    // Upper body at zero.
    EXPECT_EQ(halfSitting(c.robot, "CHEST_P"), 0.0);
    // The stance is the soles' lateral spacing at q = 0 (hips 0.175 apart, knees 19 mm inboard).
    EXPECT_NEAR(p.stance_width_m, 0.1369, 2e-4);
  }
}

TEST(RobotSetupHrp4, ComHeightInsteadOfTheKnee) {
  SetupOptions o;
  o.urdf_path = kHrp4Urdf;
  o.com_height_m = 0.76;
  const RobotProposal p = proposeRobot(o);
  TempDir dir;
  const PostureCheck c = checkPosture(p, dir);
  EXPECT_NEAR(c.com_height_m, 0.76, 1e-4);
  EXPECT_LT(c.sole_tilt_rad, 1e-6);
  EXPECT_LT(c.com_x_offset_m, 1e-3);
  EXPECT_GT(p.knee_rad, 40.0 * kPi / 180.0);  // lower than the 40 deg posture's 0.779 m
}

TEST(RobotSetupHrp4, KneeBendBeyondTheLimitsNamesTheJoint) {
  // 120 deg: the ankle pitch would pass its -0.99 rad stop; 130 deg: the knee its 2.176 rad.
  for (const auto& [knee, joint] : {std::pair<double, std::string>{120.0, "L_ANKLE_P"}, {130.0, "L_KNEE_P"}}) {
    SetupOptions o;
    o.urdf_path = kHrp4Urdf;
    o.knee_deg = knee;
    try {
      proposeRobot(o);
      ADD_FAILURE() << "expected a SetupError at " << knee << " deg";
    } catch (const SetupError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("\"" + joint + "\""), std::string::npos) << m;
      EXPECT_NE(m.find("outside its limits"), std::string::npos) << m;
      EXPECT_NE(m.find("--knee-deg"), std::string::npos) << m;
    }
  }
}

TEST(RobotSetupHrp4, ServoGainsNearTheHandWrittenOnesAndWithinTheEulerBound) {
  SetupOptions o;
  o.urdf_path = kHrp4Urdf;
  const RobotProposal p = proposeRobot(o);
  const RobotDescription hand = loadRobotDescription(kConfig + "/robots/hrp4/robot.yaml");
  std::ostringstream table;
  double worst_leg = 1.0;
  for (const auto& sd : p.servo_details) {
    const ServoModel& h = hand.servoFor(sd.joint);
    const double ratio = sd.servo.kp_Nm_per_rad / h.kp_Nm_per_rad;
    table << sd.joint << " kp " << sd.servo.kp_Nm_per_rad << " / " << h.kp_Nm_per_rad << " = " << ratio << "\n";
    // Every joint within a factor 3 of the hand-written stiffness (the hand-written gains are
    // not one rule either: the 214 Nm shoulder pitch has 1000, the 115 Nm chest pitch 4000).
    EXPECT_GT(ratio, 1.0 / 3.0) << table.str();
    EXPECT_LT(ratio, 3.0) << table.str();
    bool leg = false;
    for (const auto& l : hand.leg_joints)
      for (const auto& j : l) leg = leg || j == sd.joint;
    if (leg) worst_leg = std::max(worst_leg, std::max(ratio, 1.0 / ratio));
    // Critically damped against the armature and the swinging links.
    const double zeta = sd.servo.kd_Nms_per_rad /
                        (2.0 * std::sqrt(sd.servo.kp_Nm_per_rad * (sd.servo.armature_kgm2 + sd.reflected_inertia_kgm2)));
    EXPECT_NEAR(zeta, 1.0, 0.06) << sd.joint;
  }
  // The leg joints, which the walk depends on, within a factor 2.
  EXPECT_LT(worst_leg, 2.0) << table.str();
  ASSERT_EQ(p.stability.size(), 3u);
  for (const auto& st : p.stability) EXPECT_LE(st.two_b_plus_a, 3.0) << st.step_s << " " << st.worst_joint;
  // The default is one of the servos, and every other joint is an override.
  EXPECT_EQ(p.servo_overrides.size() + 0, p.servo_overrides.size());
  int defaults = 0;
  for (const auto& sd : p.servo_details) {
    bool overridden = false;
    for (const auto& [j, s] : p.servo_overrides) overridden = overridden || j == sd.joint;
    if (!overridden) {
      ++defaults;
      EXPECT_EQ(sd.servo.kp_Nm_per_rad, p.servo_default.kp_Nm_per_rad) << sd.joint;
      EXPECT_EQ(sd.servo.armature_kgm2, p.servo_default.armature_kgm2) << sd.joint;
    }
  }
  EXPECT_GE(defaults, 1);
  EXPECT_EQ(defaults + static_cast<int>(p.servo_overrides.size()), static_cast<int>(p.servo_details.size()));
}

TEST(RobotSetupHrp4, WrittenFileLoadsAndMatchesTheProposal) {
  TempDir dir;
  SetupOptions o;
  o.urdf_path = kHrp4Urdf;
  o.name = "hrp4_setup";
  std::ostringstream log;
  const std::string out = dir.file("robot.yaml");
  const RobotProposal p = writeRobotSetup(o, out, false, log);
  const RobotDescription r = loadRobotDescription(out);
  EXPECT_EQ(r.name, "hrp4_setup");
  EXPECT_EQ(fs::weakly_canonical(r.urdf_path), fs::weakly_canonical(kHrp4Urdf));
  EXPECT_EQ(r.leg_joints[0], p.leg_joints[0]);
  EXPECT_EQ(r.sole_frames.left, "l_sole");
  EXPECT_EQ(r.servoFor("L_KNEE_P").kp_Nm_per_rad, p.servo_details[static_cast<size_t>(
                                                       std::find_if(p.servo_details.begin(), p.servo_details.end(),
                                                                    [](const ServoProposal& s) { return s.joint == "L_KNEE_P"; }) -
                                                       p.servo_details.begin())].servo.kp_Nm_per_rad);
  // No overwrite without force.
  EXPECT_THROW(writeRobotSetup(o, out, false, log), SetupError);
  EXPECT_NO_THROW(writeRobotSetup(o, out, true, log));
  // Every guessed line says so.
  std::ifstream f(out);
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_NE(text.str().find("half_length_m: 0.112"), std::string::npos);
  EXPECT_NE(text.str().find("# guess:"), std::string::npos);
}

// ---- Unitree G1 (config/robots/g1/) -------------------------------------------------------

std::string g1Urdf() {
  if (const char* env = std::getenv("SOFTWALK_TEST_G1_URDF")) return env;
  return kConfig + "/robots/g1/g1_29dof.urdf";
}

TEST(RobotSetupG1, SoleFromTheFourSpheresAndItsLegOrder) {
  const std::string urdf = g1Urdf();
  ASSERT_TRUE(fs::exists(urdf)) << urdf;
  SetupOptions o;
  o.urdf_path = urdf;
  const RobotProposal p = proposeRobot(o);
  EXPECT_EQ(p.base_link, "pelvis");
  const std::vector<std::string> left{"left_hip_pitch_joint", "left_hip_roll_joint", "left_hip_yaw_joint",
                                      "left_knee_joint",      "left_ankle_pitch_joint", "left_ankle_roll_joint"};
  EXPECT_EQ(p.leg_joints[0], left);
  EXPECT_EQ(p.leg_joints[1][0], "right_hip_pitch_joint");
  EXPECT_EQ(p.leg_joints[1][5], "right_ankle_roll_joint");
  // Spheres at x -0.05 and 0.12, y +-0.025 / +-0.03, centres 30 mm below the ankle roll
  // frame, radius 5 mm.
  EXPECT_NEAR(p.sole_half_length_m, 0.085, 1e-3);
  EXPECT_NEAR(p.sole_half_width_m, 0.03, 1e-3);
  for (int s = 0; s < 2; ++s) {
    const FrameProposal& f = p.sole[static_cast<size_t>(s)];
    EXPECT_TRUE(f.offset);
    EXPECT_EQ(f.link, s == 0 ? "left_ankle_roll_link" : "right_ankle_roll_link");
    EXPECT_NEAR(f.xyz_m.x(), 0.035, 1e-3);
    EXPECT_NEAR(f.xyz_m.y(), 0.0, 1e-3);
    EXPECT_NEAR(f.xyz_m.z(), -0.035, 1e-4);  // 5 mm below the sphere centres
    EXPECT_LT(f.rpy_rad.norm(), 1e-6);       // the tilted hip and knee frames cancel at q = 0
    EXPECT_FALSE(f.guess.empty());
    // No F/T link: the ankle joint's origin, marked as a guess.
    EXPECT_TRUE(p.ft_sensor[static_cast<size_t>(s)].offset);
    EXPECT_LT(p.ft_sensor[static_cast<size_t>(s)].xyz_m.norm(), 1e-9);
    EXPECT_FALSE(p.ft_sensor[static_cast<size_t>(s)].guess.empty());
  }
  EXPECT_EQ(p.imu.link, "imu_in_pelvis");
  EXPECT_EQ(p.torso.link, "torso_link");
  TempDir dir;
  const PostureCheck c = checkPosture(p, dir);
  EXPECT_LT(c.sole_tilt_rad, 1e-6);
  EXPECT_LT(c.com_x_offset_m, 1e-3);
  EXPECT_NEAR(halfSitting(c.robot, "left_knee_joint"), 40.0 * kPi / 180.0, 1e-7);
}

// The options config/robots/g1 was made with: the soles --stance-width-m apart (the hip and
// ankle rolls share it, soles still level), the narrow sole's soft layer thinned until its
// roll stiffness reaches 0.4 m g h, and the hips held against the single-support load.
TEST(RobotSetupG1, StanceWidthSoftSoleAndSingleSupportStiffness) {
  const std::string urdf = g1Urdf();
  ASSERT_TRUE(fs::exists(urdf)) << urdf;
  SetupOptions o;
  o.urdf_path = urdf;
  o.knee_deg = 30.0;
  o.stance_width_m = 0.16;
  const RobotProposal p = proposeRobot(o);
  EXPECT_NEAR(p.stance_width_m, 0.16, 1e-9);
  TempDir dir;
  const PostureCheck c = checkPosture(p, dir);
  EXPECT_LT(c.sole_tilt_rad, 1e-6);
  EXPECT_LT(c.sole_height_diff_m, 1e-9);
  EXPECT_LT(c.com_x_offset_m, 1e-3);
  EXPECT_GT(std::abs(halfSitting(c.robot, "left_hip_roll_joint")), 0.01);  // narrower than at q = 0
  EXPECT_NEAR(halfSitting(c.robot, "left_hip_roll_joint"), -halfSitting(c.robot, "right_hip_roll_joint"), 1e-9);

  // Soft sole: 30 mm of the paper's foam gives 33 Nm/rad against m g h = 242 Nm/rad.
  const double mgh = p.total_mass_kg * 9.81 * p.com_height_m;
  EXPECT_NEAR(p.soft_sole_thickness_m, 0.01, 1e-12);
  EXPECT_GE(p.soft_sole_roll_Nm_per_rad, 0.4 * mgh);
  const double w = 2.0 * p.sole_half_width_m, l = 2.0 * p.sole_half_length_m;
  EXPECT_NEAR(p.soft_sole_roll_Nm_per_rad, 0.32e6 * l * w * w * w / (12.0 * 0.01), 1e-6);
  EXPECT_DOUBLE_EQ(c.robot.soft_sole.thickness_m, 0.01);  // written into the file

  // Single support: the hip roll axes are 0.116 m off the pelvis's centre line, about 34 Nm.
  for (const ServoProposal& s : p.servo_details) {
    if (s.joint != "left_hip_roll_joint" && s.joint != "right_hip_roll_joint") continue;
    EXPECT_GT(std::abs(s.load_torque_Nm), 25.0) << s.joint;
    EXPECT_LT(std::abs(s.load_torque_Nm), 45.0) << s.joint;
    EXPECT_GE(s.servo.kp_Nm_per_rad, 0.95 * std::abs(s.load_torque_Nm) / 0.008) << s.joint;
  }
}

TEST(RobotSetupHrp4, KeepsThePapersThirtyMillimetreSoftSole) {
  SetupOptions o;
  o.urdf_path = kHrp4Urdf;
  const RobotProposal p = proposeRobot(o);
  EXPECT_DOUBLE_EQ(p.soft_sole_thickness_m, 0.03);
  EXPECT_GT(p.soft_sole_roll_Nm_per_rad, p.total_mass_kg * 9.81 * p.com_height_m);
}

// ---- small URDFs ---------------------------------------------------------------------------

std::string inertial(double mass, double i) {
  std::ostringstream s;
  s << "<inertial><origin xyz=\"0 0 0\"/><mass value=\"" << mass << "\"/><inertia ixx=\"" << i << "\" iyy=\"" << i
    << "\" izz=\"" << i << "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
  return s.str();
}

/// A biped: pelvis, `legs` legs of hip yaw/roll/pitch, knee, ankle pitch/roll, a foot fixed
/// below with `foot_collision`, and a chest on a waist joint. `extra` goes inside <robot>.
std::string biped(const std::string& foot_collision, int legs = 2, const std::string& extra = "") {
  std::ostringstream u;
  u << "<?xml version=\"1.0\"?>\n<robot name=\"toy\">\n";
  u << "<link name=\"pelvis\">" << inertial(5.0, 0.05)
    << "<collision><geometry><box size=\"0.2 0.25 0.15\"/></geometry></collision></link>\n";
  u << "<link name=\"chest\">" << inertial(8.0, 0.1)
    << "<collision><origin xyz=\"0 0 0.2\"/><geometry><box size=\"0.2 0.3 0.4\"/></geometry></collision></link>\n";
  u << "<joint name=\"waist\" type=\"revolute\"><parent link=\"pelvis\"/><child link=\"chest\"/>"
       "<origin xyz=\"0 0 0.1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"100\" velocity=\"5\"/></joint>\n";
  const char* names[6] = {"hip_y", "hip_r", "hip_p", "knee", "ankle_p", "ankle_r"};
  const char* axes[6] = {"0 0 1", "1 0 0", "0 1 0", "0 1 0", "0 1 0", "1 0 0"};
  const char* offs[6] = {"0 Y -0.1", "0 0 0", "0 0 0", "0 0 -0.3", "0 0 -0.3", "0 0 0"};
  for (int s = 0; s < legs; ++s) {
    const std::string side = s == 0 ? "l_" : "r_";
    const std::string y = s == 0 ? "0.1" : "-0.1";
    std::string parent = "pelvis";
    for (int i = 0; i < 6; ++i) {
      const std::string link = side + names[i] + "_link";
      std::string off = offs[i];
      if (off.find('Y') != std::string::npos) off.replace(off.find('Y'), 1, y);
      const char* lim = i == 3 ? "lower=\"0\" upper=\"2.5\"" : "lower=\"-1.5\" upper=\"1.5\"";
      // Thigh and shank cylinders on the hip pitch and knee links; the others bare.
      u << "<link name=\"" << link << "\">" << inertial(1.0, 0.01)
        << (i == 2 || i == 3
                ? "<collision><origin xyz=\"0 0 -0.15\"/><geometry><cylinder radius=\"0.04\" length=\"0.26\"/></geometry></collision>"
                : "")
        << "</link>\n";
      u << "<joint name=\"" << side << names[i] << "\" type=\"revolute\"><parent link=\"" << parent << "\"/><child link=\""
        << link << "\"/><origin xyz=\"" << off << "\"/><axis xyz=\"" << axes[i] << "\"/><limit " << lim
        << " effort=\"100\" velocity=\"5\"/></joint>\n";
      parent = link;
    }
    u << "<link name=\"" << side << "foot\">" << inertial(0.5, 0.002) << foot_collision << "</link>\n";
    u << "<joint name=\"" << side << "foot_fixed\" type=\"fixed\"><parent link=\"" << parent << "\"/><child link=\"" << side
      << "foot\"/><origin xyz=\"0 0 -0.05\"/></joint>\n";
  }
  u << extra << "</robot>\n";
  return u.str();
}

const std::string kBoxFoot =
    "<collision><origin xyz=\"0.02 0 -0.01\"/><geometry><box size=\"0.2 0.1 0.02\"/></geometry></collision>";

std::string errorOf(const std::string& urdf_text, const TempDir& dir) {
  SetupOptions o;
  o.urdf_path = dir.write("robot.urdf", urdf_text);
  try {
    proposeRobot(o);
  } catch (const SetupError& e) {
    return e.what();
  }
  return "";
}

TEST(RobotSetupToy, BoxFeetMakeTheSoleAndTheGuessesAreMarked) {
  TempDir dir;
  SetupOptions o;
  o.urdf_path = dir.write("toy.urdf", biped(kBoxFoot));
  const RobotProposal p = proposeRobot(o);
  EXPECT_EQ(p.base_link, "pelvis");
  EXPECT_EQ(p.leg_joints[0].front(), "l_hip_y");
  EXPECT_EQ(p.leg_joints[1].back(), "r_ankle_r");
  EXPECT_EQ(p.foot_link[0], "l_foot");
  EXPECT_NEAR(p.sole_half_length_m, 0.1, 1e-9);
  EXPECT_NEAR(p.sole_half_width_m, 0.05, 1e-9);
  EXPECT_NEAR(p.sole[0].xyz_m.x(), 0.02, 1e-9);
  EXPECT_NEAR(p.sole[0].xyz_m.z(), -0.02, 1e-9);
  // The F/T guess at the ankle roll joint's origin: 5 cm above the foot link.
  EXPECT_NEAR(p.ft_sensor[0].xyz_m.z(), 0.05, 1e-9);
  EXPECT_FALSE(p.ft_sensor[0].guess.empty());
  // No IMU link: the base origin, a guess; no link named torso: the upper-body chain.
  EXPECT_EQ(p.imu.link, "pelvis");
  EXPECT_FALSE(p.imu.guess.empty());
  EXPECT_EQ(p.torso.link, "chest");
  EXPECT_FALSE(p.torso.guess.empty());
  const PostureCheck c = checkPosture(p, dir);
  EXPECT_LT(c.sole_tilt_rad, 1e-6);
  EXPECT_LT(c.com_x_offset_m, 1e-3);
  std::ifstream f(dir.file("robot.yaml"));
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_NE(text.str().find("imu: {link: pelvis}"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("# guess: the URDF has no IMU link"), std::string::npos) << text.str();
}

TEST(RobotSetupToy, MeshOnlyFeetWithMissingMeshesNameTheFootLink) {
  TempDir dir;
  const std::string m = errorOf(
      biped("<collision><geometry><mesh filename=\"package://toy_description/meshes/foot.STL\"/></geometry></collision>"),
      dir);
  ASSERT_FALSE(m.empty());
  EXPECT_NE(m.find("l_ankle_r_link"), std::string::npos) << m;  // the foot: the ankle link and what is fixed to it
  EXPECT_NE(m.find("foot.STL"), std::string::npos) << m;
  EXPECT_NE(m.find("frames.left_sole"), std::string::npos) << m;
  EXPECT_NE(m.find("sole.half_length_m"), std::string::npos) << m;
}

TEST(RobotSetupToy, AReadableStlFootMakesTheSole) {
  TempDir dir;
  // An ASCII STL: one quad (two triangles) 0.16 x 0.08 m at z = -0.02 of the foot, and a
  // point above it.
  dir.write("foot.stl",
            "solid foot\n"
            "facet normal 0 0 -1\n outer loop\n  vertex -0.08 -0.04 -0.02\n  vertex 0.08 -0.04 -0.02\n  vertex 0.08 0.04 -0.02\n endloop\nendfacet\n"
            "facet normal 0 0 -1\n outer loop\n  vertex -0.08 -0.04 -0.02\n  vertex 0.08 0.04 -0.02\n  vertex -0.08 0.04 -0.02\n endloop\nendfacet\n"
            "facet normal 0 0 1\n outer loop\n  vertex 0 0 0.03\n  vertex 0.01 0 0.03\n  vertex 0 0.01 0.03\n endloop\nendfacet\n"
            "endsolid foot\n");
  SetupOptions o;
  o.urdf_path = dir.write("toy.urdf", biped("<collision><geometry><mesh filename=\"foot.stl\"/></geometry></collision>"));
  const RobotProposal p = proposeRobot(o);
  EXPECT_NEAR(p.sole_half_length_m, 0.08, 1e-6);
  EXPECT_NEAR(p.sole_half_width_m, 0.04, 1e-6);
  EXPECT_NEAR(p.sole[1].xyz_m.z(), -0.02, 1e-6);
}

TEST(RobotSetupToy, OneLegNamesWhatIsMissing) {
  TempDir dir;
  const std::string m = errorOf(biped(kBoxFoot, 1), dir);
  ASSERT_FALSE(m.empty());
  EXPECT_NE(m.find("one leg"), std::string::npos) << m;
  EXPECT_NE(m.find("l_foot"), std::string::npos) << m;
  EXPECT_NE(m.find("right (y < 0)"), std::string::npos) << m;
}

TEST(RobotSetupToy, NoJointsAndNoLegsAreErrorsNotCrashes) {
  TempDir dir;
  const std::string none = errorOf(
      "<robot name=\"brick\"><link name=\"a\">" + inertial(1.0, 0.01) + "</link></robot>", dir);
  EXPECT_NE(none.find("no actuated joint"), std::string::npos) << none;
  // An arm of 3 joints: no leg.
  std::string arm = "<robot name=\"arm\"><link name=\"b\">" + inertial(1.0, 0.01) + "</link>";
  std::string parent = "b";
  for (int i = 0; i < 3; ++i) {
    const std::string l = "l" + std::to_string(i);
    arm += "<link name=\"" + l + "\">" + inertial(1.0, 0.01) + "</link><joint name=\"j" + std::to_string(i) +
           "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" + l +
           "\"/><origin xyz=\"0 0.1 -0.2\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>";
    parent = l;
  }
  arm += "</robot>";
  const std::string noleg = errorOf(arm, dir);
  EXPECT_NE(noleg.find("no leg found"), std::string::npos) << noleg;
  EXPECT_NE(noleg.find("3 actuated joint"), std::string::npos) << noleg;
  // Not a URDF at all, and a missing file.
  EXPECT_FALSE(errorOf("<robot name=\"x\"><joint name=\"j\" type=\"fixed\"></robot>", dir).empty());
  SetupOptions o;
  o.urdf_path = dir.file("missing.urdf");
  try {
    proposeRobot(o);
    FAIL();
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.urdf"), std::string::npos) << e.what();
  }
}

TEST(RobotSetupToy, MasslessWorldRootIsNamed) {
  TempDir dir;
  std::string u = biped(kBoxFoot);
  u.replace(u.find("<link name=\"pelvis\">"), 0,
            "<link name=\"world\"/><joint name=\"world_to_pelvis\" type=\"fixed\"><parent link=\"world\"/>"
            "<child link=\"pelvis\"/></joint>");
  const std::string m = errorOf(u, dir);
  EXPECT_NE(m.find("\"world\""), std::string::npos) << m;
  EXPECT_NE(m.find("\"pelvis\""), std::string::npos) << m;
}

TEST(RobotSetupToy, ImplausibleInertiasAreFlaggedWithAPlausibleValue) {
  TempDir dir;
  const std::string extra =
      // identity inertia on a 0.3 kg link
      "<link name=\"camera\"><inertial><mass value=\"0.3\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
      "<visual><geometry><box size=\"0.05 0.1 0.03\"/></geometry></visual></link>"
      "<joint name=\"camera_fixed\" type=\"fixed\"><parent link=\"chest\"/><child link=\"camera\"/><origin xyz=\"0.1 0 0.4\"/></joint>"
      // principal moments 0.01, 0.01, 0.05: 0.01 + 0.01 < 0.05
      "<link name=\"bad_arm\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.05\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
      "<collision><geometry><box size=\"0.1 0.1 0.3\"/></geometry></collision></link>"
      "<joint name=\"bad_arm_fixed\" type=\"fixed\"><parent link=\"chest\"/><child link=\"bad_arm\"/><origin xyz=\"0 0.2 0.3\"/></joint>"
      // a 1 kg placeholder on a frame
      "<link name=\"marker\"><inertial><mass value=\"1\"/><inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>"
      "<joint name=\"marker_fixed\" type=\"fixed\"><parent link=\"pelvis\"/><child link=\"marker\"/><origin xyz=\"0 0 0.05\"/></joint>"
      // 2 kg in a 4 cm ball with a 0.5 m radius of gyration
      "<link name=\"lump\"><inertial><mass value=\"2\"/><inertia ixx=\"0.5\" iyy=\"0.5\" izz=\"0.5\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
      "<collision><geometry><sphere radius=\"0.04\"/></geometry></collision></link>"
      "<joint name=\"lump_fixed\" type=\"fixed\"><parent link=\"chest\"/><child link=\"lump\"/><origin xyz=\"0 0 0.3\"/></joint>";
  SetupOptions o;
  o.urdf_path = dir.write("toy.urdf", biped(kBoxFoot, 2, extra));
  const RobotProposal p = proposeRobot(o);
  std::map<std::string, std::string> found;
  for (const auto& i : p.inertia_issues) found[i.link] = i.problem + " | " + i.suggestion;
  ASSERT_EQ(found.count("camera"), 1u);
  EXPECT_NE(found["camera"].find("identity"), std::string::npos) << found["camera"];
  EXPECT_NE(found["camera"].find("ixx="), std::string::npos) << found["camera"];
  ASSERT_EQ(found.count("bad_arm"), 1u);
  EXPECT_NE(found["bad_arm"].find("triangle"), std::string::npos) << found["bad_arm"];
  ASSERT_EQ(found.count("marker"), 1u);
  EXPECT_NE(found["marker"].find("1 kg"), std::string::npos) << found["marker"];
  ASSERT_EQ(found.count("lump"), 1u);
  EXPECT_NE(found["lump"].find("radius of gyration"), std::string::npos) << found["lump"];
  // The legs' plausible 1 kg / 0.01 kg m^2 links are not flagged.
  EXPECT_EQ(found.count("l_knee_link"), 0u);
  EXPECT_EQ(found.size(), 4u);
  // Written into the YAML as comments, which cannot fix the URDF.
  const std::string text = robotYaml(p, dir.file("robot.yaml"));
  EXPECT_NE(text.find("#   link camera: identity"), std::string::npos) << text;
  EXPECT_NE(text.find("this file cannot fix them"), std::string::npos);
}

// ---- the check's verdict ---------------------------------------------------------------------

TEST(RobotSetupCheck, VerdictNamesTheFailureAndTheKeys) {
  const CheckRun ok = judgeRun("stand", false, 0, 0,
                               "{\"fell\": false, \"completed\": true, \"sim_time_s\": 10, \"max_tilt_deg\": 0.2}");
  EXPECT_TRUE(ok.passed);
  const CheckRun fell = judgeRun("walk", true, 4, 1,
                                 "{\"fell\": true, \"completed\": false, \"sim_time_s\": 8.87, \"max_tilt_deg\": 30.2, "
                                 "\"steps_completed\": 1, \"com_error_rms_m\": 0.01}");
  EXPECT_FALSE(fell.passed);
  EXPECT_NE(fell.diagnosis.find("fell at t = 8.87 s"), std::string::npos) << fell.diagnosis;
  EXPECT_NE(fell.diagnosis.find("1 of 4 steps"), std::string::npos) << fell.diagnosis;
  EXPECT_NE(fell.diagnosis.find("sole.half_length_m"), std::string::npos) << fell.diagnosis;
  const CheckRun at_once = judgeRun("stand", false, 0, 1,
                                    "{\"fell\": true, \"completed\": false, \"sim_time_s\": 0.1, \"max_tilt_deg\": 31}");
  EXPECT_NE(at_once.diagnosis.find("half_sitting_deg"), std::string::npos) << at_once.diagnosis;
  EXPECT_NE(at_once.diagnosis.find("frames.left_sole"), std::string::npos) << at_once.diagnosis;
  const CheckRun short_walk = judgeRun("walk", true, 4, 0,
                                       "{\"fell\": false, \"completed\": true, \"steps_completed\": 3}");
  EXPECT_FALSE(short_walk.passed);
  const CheckRun garbage = judgeRun("walk", true, 4, 1, "not json {");
  EXPECT_FALSE(garbage.passed);
  EXPECT_NE(garbage.diagnosis.find("no summary"), std::string::npos) << garbage.diagnosis;
}

TEST(RobotSetupCheck, ConfigurationErrorsExitTwo) {
  std::ostringstream out, err;
  CheckOptions o;
  o.robot_yaml = "/nonexistent/robot.yaml";
  o.sim_path = "/bin/true";
  o.config_dir = kConfig;
  EXPECT_EQ(runCheck(o, out, err), 2);
  EXPECT_NE(err.str().find("/nonexistent/robot.yaml"), std::string::npos) << err.str();
  std::ostringstream err2;
  o.robot_yaml = kConfig + "/robots/hrp4/robot.yaml";
  o.sim_path = "/nonexistent/softwalk-sim";
  EXPECT_EQ(runCheck(o, out, err2), 2);
  EXPECT_NE(err2.str().find("softwalk-sim not found"), std::string::npos) << err2.str();
}

}  // namespace
}  // namespace softwalk::setup
