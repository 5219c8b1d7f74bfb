// The generated MJCF: every URDF frame kept, servos and sensors where the URDF says,
// contacts limited to the feet, clear errors for robots the world cannot simulate.
//
// The test robot (test_robot::urdf()) is a small HRP-4-like biped written for these tests:
// masses from HRP-4's legs, F/T sensor frames rotated with respect to the feet (the right
// one upside down) and an IMU rotated with respect to the pelvis, so that frame mistakes
// show up as sign errors. The MuJoCo HAL tests use it too.
#include "softwalk/sim/world.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

namespace softwalk::sim::test_robot {

namespace {

std::string leg(const std::string& side, double y) {
  const std::string S = side == "l" ? "L" : "R";
  // Right F/T frame: z down and yawed; left: yawed by 90 degrees (the left foot link undoes
  // the rotation so that the foot is level).
  const std::string ft_rpy = side == "l" ? "0 0 1.5707963267948966" : "3.141592653589793 0 0.3";
  const std::string foot_rpy = "0 0 -1.5707963267948966";
  auto link = [](const std::string& name, double mass, const std::string& com) {
    return "  <link name=\"" + name + "\"><inertial><origin xyz=\"" + com +
           "\" rpy=\"0.1 0.2 0.3\"/><mass value=\"" + std::to_string(mass) +
           "\"/><inertia ixx=\"0.004\" iyy=\"0.005\" izz=\"0.003\" ixy=\"0.0001\" ixz=\"0\" "
           "iyz=\"0\"/></inertial></link>\n";
  };
  auto joint = [](const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& xyz, const std::string& axis, double lo, double hi,
                  double effort) {
    return "  <joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/><origin xyz=\"" + xyz + "\"/><axis xyz=\"" + axis +
           "\"/><limit lower=\"" + std::to_string(lo) + "\" upper=\"" + std::to_string(hi) +
           "\" effort=\"" + std::to_string(effort) + "\" velocity=\"5\"/></joint>\n";
  };
  const std::string p = side + "_";
  std::string x;
  x += link(p + "hip_y_link", 1.136, "0 0 -0.02");
  x += joint(S + "_HIP_Y", "body", p + "hip_y_link", "0 " + std::to_string(y) + " -0.05", "0 0 1",
             -0.785, 0.785, 41.7);
  x += link(p + "hip_r_link", 0.585, "0 0 0");
  x += joint(S + "_HIP_R", p + "hip_y_link", p + "hip_r_link", "0 0 0", "1 0 0", -0.436, 0.436,
             224.9);
  x += link(p + "hip_p_link", 2.065, "0 0 -0.15");
  x += joint(S + "_HIP_P", p + "hip_r_link", p + "hip_p_link", "0 0 0", "0 1 0", -1.344, 0.419, 115);
  x += link(p + "knee_link", 2.081, "0 0 -0.15");
  x += joint(S + "_KNEE_P", p + "hip_p_link", p + "knee_link", "0 0 -0.358", "0 1 0", 0.012, 2.176,
             243);
  x += link(p + "ankle_p_link", 0.268, "0 0 0");
  x += joint(S + "_ANKLE_P", p + "knee_link", p + "ankle_p_link", "0 0 -0.341", "0 1 0", -0.990,
             0.267, 163);
  x += link(p + "ankle_r_link", 0.723, "0 0 -0.01");
  x += joint(S + "_ANKLE_R", p + "ankle_p_link", p + "ankle_r_link", "0 0 0", "1 0 0", -0.593,
             0.593, 42.1);
  const std::string foot =
      "  <link name=\"" + p + "foot\"><inertial><origin xyz=\"0.01 0 -0.03\"/><mass value=\"0.578\"/>"
      "<inertia ixx=\"0.001\" iyy=\"0.003\" izz=\"0.003\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
      "<collision><origin xyz=\"0.01 0 -0.038\"/><geometry><box size=\"0.224 0.13 0.03\"/>"
      "</geometry></collision></link>\n";
  if (side == "l") {
    // Left: the F/T frame is a massless link between ankle and foot (the sensor cut).
    x += "  <link name=\"" + p + "ankle_ft\"/>\n";
    x += "  <joint name=\"" + p + "ankle_ft_fixed\" type=\"fixed\"><parent link=\"" + p +
         "ankle_r_link\"/><child link=\"" + p + "ankle_ft\"/><origin xyz=\"0 0 -0.04\" rpy=\"" +
         ft_rpy + "\"/></joint>\n";
    x += foot;
    x += "  <joint name=\"" + p + "foot_fixed\" type=\"fixed\"><parent link=\"" + p +
         "ankle_ft\"/><child link=\"" + p + "foot\"/><origin xyz=\"0 0 0\" rpy=\"" + foot_rpy +
         "\"/></joint>\n";
  } else {
    // Right: the foot hangs from the ankle, the F/T frame is a leaf fixed on the foot (the
    // layout of the project's HRP-4 URDF), slightly off the foot origin.
    x += foot;
    x += "  <joint name=\"" + p + "foot_fixed\" type=\"fixed\"><parent link=\"" + p +
         "ankle_r_link\"/><child link=\"" + p + "foot\"/><origin xyz=\"0 0 -0.04\"/></joint>\n";
    x += "  <link name=\"" + p + "ankle_ft\"/>\n";
    x += "  <joint name=\"" + p + "ankle_ft_fixed\" type=\"fixed\"><parent link=\"" + p +
         "foot\"/><child link=\"" + p + "ankle_ft\"/><origin xyz=\"0.005 -0.003 0.002\" rpy=\"" +
         ft_rpy + "\"/></joint>\n";
  }
  x += "  <link name=\"" + p + "sole\"/>\n";
  x += "  <joint name=\"" + p + "sole_fixed\" type=\"fixed\"><parent link=\"" + p +
       "foot\"/><child link=\"" + p + "sole\"/><origin xyz=\"0.01 0 -0.053\"/></joint>\n";
  return x;
}

}  // namespace

std::string urdf() {
  std::string x = "<?xml version=\"1.0\"?>\n<robot name=\"test_biped\">\n";
  x += "  <link name=\"body\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"6.93\"/>"
       "<inertia ixx=\"0.05\" iyy=\"0.04\" izz=\"0.04\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
       "<collision><geometry><box size=\"0.15 0.25 0.12\"/></geometry></collision></link>\n";
  x += "  <link name=\"imu\"/>\n  <joint name=\"imu_fixed\" type=\"fixed\"><parent link=\"body\"/>"
       "<child link=\"imu\"/><origin xyz=\"0.05 0.01 0.12\" rpy=\"0.3 -0.2 1.0\"/></joint>\n";
  x += "  <link name=\"chest\"><inertial><origin xyz=\"0 0 0.2\"/><mass value=\"12.0\"/>"
       "<inertia ixx=\"0.3\" iyy=\"0.3\" izz=\"0.1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
       "<collision><origin xyz=\"0 0 0.2\"/><geometry><box size=\"0.2 0.3 0.3\"/></geometry>"
       "</collision></link>\n";
  x += "  <joint name=\"CHEST_P\" type=\"revolute\"><parent link=\"body\"/><child link=\"chest\"/>"
       "<origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit lower=\"-0.5\" upper=\"0.8\" "
       "effort=\"200\" velocity=\"3\"/></joint>\n";
  x += leg("l", 0.0875);
  x += leg("r", -0.0875);
  x += "</robot>\n";
  return x;
}

double totalMassKg() { return 6.93 + 12.0 + 2 * (1.136 + 0.585 + 2.065 + 2.081 + 0.268 + 0.723 + 0.578); }

std::string writeUrdf() {
  static const std::string path = [] {
    char tmpl[] = "/tmp/softwalk_sim_test_XXXXXX";
    const char* dir = mkdtemp(tmpl);
    const std::string p = std::string(dir ? dir : "/tmp") + "/test_biped.urdf";
    std::ofstream(p) << urdf();
    return p;
  }();
  return path;
}

RobotDescription description() {
  RobotDescription d;
  d.name = "test_biped";
  d.urdf_path = writeUrdf();
  d.base_link = "body";
  d.sole_frames = {"l_sole", "r_sole"};
  d.ft_sensor_frames = {"l_ankle_ft", "r_ankle_ft"};
  d.imu_frame = "imu";
  d.torso_frame = "chest";
  for (const char* s : {"L", "R"}) {
    auto& legs = d.leg_joints[std::string(s) == "L" ? 0 : 1];
    for (const char* j : {"_HIP_Y", "_HIP_R", "_HIP_P", "_KNEE_P", "_ANKLE_P", "_ANKLE_R"})
      legs.push_back(std::string(s) + j);
  }
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (const char* s : {"L", "R"}) {
    d.half_sitting.emplace_back(std::string(s) + "_HIP_P", -22.2 * kDeg);
    d.half_sitting.emplace_back(std::string(s) + "_KNEE_P", 41.2 * kDeg);
    d.half_sitting.emplace_back(std::string(s) + "_ANKLE_P", -18.9 * kDeg);
  }
  d.half_sitting.emplace_back("CHEST_P", 8.0 * kDeg);
  d.sole = {0.112, 0.065, 0.7};
  d.servo_default = {3000.0, 30.0, 0.1, 1.0};
  d.servo_overrides.emplace_back("CHEST_P", ServoModel{5000.0, 50.0, 0.2, 2.0});
  return d;
}

}  // namespace softwalk::sim::test_robot

namespace softwalk::sim {
namespace {

struct LoadedModel {
  mjModel* m = nullptr;
  ~LoadedModel() {
    if (m) mj_deleteModel(m);
  }
};

void load(const WorldModel& w, LoadedModel& out, std::string& error) {
  std::unique_ptr<mjVFS> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  ASSERT_EQ(mj_makeEmptyFileVFS(vfs.get(), "w.xml", static_cast<int>(w.mjcf.size())), 0);
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "w.xml")], w.mjcf.data(), w.mjcf.size());
  char err[512] = "";
  out.m = mj_loadXML("w.xml", vfs.get(), err, sizeof(err));
  error = err;
  mj_deleteVFS(vfs.get());
}

TEST(World, EveryUrdfFrameIsABodyAndASite) {
  const WorldModel w = buildWorld(test_robot::description(), WorldOptions{});
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  for (const char* frame : {"body", "imu", "chest", "l_ankle_ft", "r_ankle_ft", "l_foot", "r_foot",
                            "l_sole", "r_sole", "l_knee_link"}) {
    EXPECT_GE(mj_name2id(lm.m, mjOBJ_BODY, frame), 0) << frame;
    EXPECT_GE(mj_name2id(lm.m, mjOBJ_SITE, frame), 0) << frame;
  }
  // Floating base on the URDF root, and nothing else free.
  const int root = mj_name2id(lm.m, mjOBJ_BODY, "body");
  ASSERT_EQ(lm.m->body_jntnum[root], 1);
  EXPECT_EQ(lm.m->jnt_type[lm.m->body_jntadr[root]], mjJNT_FREE);
  EXPECT_EQ(lm.m->nq, 7 + 13);
  EXPECT_EQ(lm.m->nv, 6 + 13);
}

TEST(World, MassAndInertiaComeFromTheUrdf) {
  const WorldModel w = buildWorld(test_robot::description(), WorldOptions{});
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  const int root = mj_name2id(lm.m, mjOBJ_BODY, "body");
  EXPECT_NEAR(lm.m->body_subtreemass[root], test_robot::totalMassKg(), 1e-9);
  EXPECT_NEAR(w.total_mass_kg, test_robot::totalMassKg(), 1e-9);
  // The foot's collision box adds no mass (inertia from the URDF only).
  EXPECT_NEAR(lm.m->body_mass[mj_name2id(lm.m, mjOBJ_BODY, "l_foot")], 0.578, 1e-12);
  EXPECT_NEAR(lm.m->body_mass[mj_name2id(lm.m, mjOBJ_BODY, "l_ankle_ft")], 0.0, 1e-12);
  EXPECT_NEAR(w.mass_below_ft_kg[0], 0.578, 1e-12);
  EXPECT_NEAR(w.mass_below_ft_kg[1], 0.578, 1e-12);
  // The inertial frame is rotated (rpy 0.1 0.2 0.3): the trace is invariant.
  const int knee = mj_name2id(lm.m, mjOBJ_BODY, "l_knee_link");
  const double* in = lm.m->body_inertia + 3 * knee;
  EXPECT_NEAR(in[0] + in[1] + in[2], 0.004 + 0.005 + 0.003, 1e-9);
}

TEST(World, ServosFollowTheServoModelAndUrdfEffort) {
  const RobotDescription d = test_robot::description();
  const WorldModel w = buildWorld(d, WorldOptions{});
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  EXPECT_EQ(lm.m->nu, 13);
  EXPECT_EQ(w.joints.size(), 13u);
  auto check = [&](const char* joint, double effort, const ServoModel& s) {
    const int a = mj_name2id(lm.m, mjOBJ_ACTUATOR, joint);
    const int j = mj_name2id(lm.m, mjOBJ_JOINT, joint);
    ASSERT_GE(a, 0) << joint;
    ASSERT_GE(j, 0) << joint;
    EXPECT_EQ(lm.m->actuator_trnid[2 * a], j);
    EXPECT_EQ(lm.m->actuator_forcelimited[a], 1);
    EXPECT_DOUBLE_EQ(lm.m->actuator_forcerange[2 * a], -effort);
    EXPECT_DOUBLE_EQ(lm.m->actuator_forcerange[2 * a + 1], effort);
    EXPECT_DOUBLE_EQ(lm.m->actuator_gainprm[a * mjNGAIN], s.kp_Nm_per_rad);
    EXPECT_DOUBLE_EQ(lm.m->actuator_biasprm[a * mjNBIAS + 1], -s.kp_Nm_per_rad);
    EXPECT_DOUBLE_EQ(lm.m->actuator_biasprm[a * mjNBIAS + 2], -s.kd_Nms_per_rad);
    const int dof = lm.m->jnt_dofadr[j];
    EXPECT_DOUBLE_EQ(lm.m->dof_armature[dof], s.armature_kgm2);
    EXPECT_DOUBLE_EQ(lm.m->dof_damping[dof], s.damping_Nms_per_rad);
    EXPECT_EQ(lm.m->jnt_limited[j], 1);
  };
  check("R_KNEE_P", 243.0, d.servo_default);
  check("L_ANKLE_R", 42.1, d.servo_default);
  check("CHEST_P", 200.0, d.servo_overrides[0].second);
  const int knee = mj_name2id(lm.m, mjOBJ_JOINT, "L_KNEE_P");
  EXPECT_DOUBLE_EQ(lm.m->jnt_range[2 * knee], 0.012);
  EXPECT_DOUBLE_EQ(lm.m->jnt_range[2 * knee + 1], 2.176);
}

TEST(World, OnlyFeetTouchTheGround) {
  const RobotDescription d = test_robot::description();
  const WorldModel w = buildWorld(d, WorldOptions{});
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  const int ground = mj_name2id(lm.m, mjOBJ_GEOM, kGroundGeomName);
  ASSERT_GE(ground, 0);
  auto collides = [&](int a, int b) {
    return (lm.m->geom_contype[a] & lm.m->geom_conaffinity[b]) ||
           (lm.m->geom_contype[b] & lm.m->geom_conaffinity[a]);
  };
  int feet = 0;
  for (int g = 0; g < lm.m->ngeom; ++g) {
    if (g == ground) continue;
    const std::string body = mj_id2name(lm.m, mjOBJ_BODY, lm.m->geom_bodyid[g]);
    // The soles (boxes of the description's sole rectangle on the sole frames), not the
    // URDF's foot collisions, which are display only.
    const bool is_foot = body == "l_sole" || body == "r_sole";
    EXPECT_EQ(static_cast<bool>(collides(g, ground)), is_foot) << body;
    for (int h = 0; h < lm.m->ngeom; ++h)
      if (h != ground) {
        EXPECT_FALSE(collides(g, h)) << body << " collides with a robot geom";
      }
    if (is_foot) {
      ++feet;
      EXPECT_DOUBLE_EQ(lm.m->geom_friction[3 * g], d.sole.friction);
      EXPECT_EQ(lm.m->geom_type[g], mjGEOM_BOX);
    }
  }
  EXPECT_EQ(feet, 2);
  EXPECT_DOUBLE_EQ(lm.m->geom_friction[3 * ground], d.sole.friction);
  // Sized to the model, not MuJoCo's large defaults.
  EXPECT_LE(lm.m->njmax, 400);
  EXPECT_GE(lm.m->nconmax, 16);
}

TEST(World, SensorsSitOnTheUrdfFrames) {
  const RobotDescription d = test_robot::description();
  const WorldModel w = buildWorld(d, WorldOptions{});
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  auto sensorSite = [&](const std::string& name, int type) {
    const int s = mj_name2id(lm.m, mjOBJ_SENSOR, name.c_str());
    EXPECT_GE(s, 0) << name;
    if (s < 0) return std::string();
    EXPECT_EQ(lm.m->sensor_type[s], type) << name;
    return std::string(mj_id2name(lm.m, mjOBJ_SITE, lm.m->sensor_objid[s]));
  };
  for (Side s : kSides) {
    EXPECT_EQ(sensorSite(forceSensorName(d.ft_sensor_frames[s]), mjSENS_FORCE), d.ft_sensor_frames[s]);
    EXPECT_EQ(sensorSite(torqueSensorName(d.ft_sensor_frames[s]), mjSENS_TORQUE), d.ft_sensor_frames[s]);
  }
  EXPECT_EQ(sensorSite(imuQuatSensorName("imu"), mjSENS_FRAMEQUAT), "imu");
  EXPECT_EQ(sensorSite(imuGyroSensorName("imu"), mjSENS_GYRO), "imu");
  EXPECT_EQ(sensorSite(imuAccelSensorName("imu"), mjSENS_ACCELEROMETER), "imu");
  EXPECT_DOUBLE_EQ(lm.m->opt.timestep, 0.001);
  EXPECT_DOUBLE_EQ(lm.m->opt.gravity[2], -9.81);

  // Left: the F/T frame link is the sensor body. Right: a leaf frame on the foot, so the
  // sensor sits on the foot body, at the frame's pose.
  EXPECT_EQ(w.ft_sensor_body[0], "l_ankle_ft");
  EXPECT_EQ(w.ft_sensor_body[1], "r_foot");
  const int r_site = mj_name2id(lm.m, mjOBJ_SITE, "r_ankle_ft");
  ASSERT_GE(r_site, 0);
  EXPECT_EQ(std::string(mj_id2name(lm.m, mjOBJ_BODY, lm.m->site_bodyid[r_site])), "r_foot");
  mjData* data = mj_makeData(lm.m);
  for (int i = 7; i < lm.m->nq; ++i) data->qpos[i] = 0.1 * (i - 12);  // an arbitrary posture
  mj_kinematics(lm.m, data);
  const int r_frame_body = mj_name2id(lm.m, mjOBJ_BODY, "r_ankle_ft");
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(data->site_xpos[3 * r_site + i], data->xpos[3 * r_frame_body + i], 1e-12);
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(data->site_xmat[9 * r_site + i], data->xmat[9 * r_frame_body + i], 1e-12);
  mj_deleteData(data);
}

TEST(World, TimestepAndContactTimeConstantFromOptions) {
  WorldOptions o;
  o.timestep_s = 0.0005;
  o.rigid_contact_timeconst_s = 0.0001;  // below 2 steps: raised to 2 steps
  const WorldModel w = buildWorld(test_robot::description(), o);
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  EXPECT_DOUBLE_EQ(lm.m->opt.timestep, 0.0005);
  const int foot = mj_name2id(lm.m, mjOBJ_GEOM, "l_sole_sole");
  ASSERT_GE(foot, 0);
  EXPECT_DOUBLE_EQ(lm.m->geom_solref[mjNREF * foot], 0.001);
}

template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(World, ClearErrors) {
  RobotDescription d = test_robot::description();
  d.imu_frame = "no_such_imu";
  EXPECT_NE(errorOf([&] { buildWorld(d, WorldOptions{}); }).find("\"no_such_imu\""),
            std::string::npos);

  // An F/T frame that does not cut the leg above the sole cannot measure the sole load.
  d = test_robot::description();
  d.ft_sensor_frames.left = "l_knee_link";
  d.ft_sensor_frames.right = "l_ankle_ft";
  const std::string e1 = errorOf([&] { buildWorld(d, WorldOptions{}); });
  EXPECT_NE(e1.find("r_sole"), std::string::npos) << e1;

  d = test_robot::description();
  d.urdf_path = "/nonexistent/robot.urdf";
  EXPECT_NE(errorOf([&] { buildWorld(d, WorldOptions{}); }).find("/nonexistent/robot.urdf"),
            std::string::npos);

  d = test_robot::description();
  d.servo_overrides.emplace_back("l_foot_fixed", ServoModel{});
  EXPECT_NE(errorOf([&] { buildWorld(d, WorldOptions{}); }).find("l_foot_fixed"), std::string::npos);

  // A servo the explicit Euler step cannot hold (kd h / armature = 3, and the knee's links
  // add too little inertia) is refused once the model is compiled (the check needs its mass
  // matrix), and the implicit integrator accepts it.
  d = test_robot::description();
  d.servo_overrides.emplace_back("L_KNEE_P", ServoModel{3000.0, 300.0, 0.1, 1.0});
  auto loadAndFinish = [&](const WorldOptions& o) {
    const WorldModel w = buildWorld(d, o);
    LoadedModel lm;
    std::string err;
    load(w, lm, err);
    if (!lm.m) throw std::runtime_error(err);
    finishLoadedModel(w, lm.m);
  };
  const std::string e3 = errorOf([&] { loadAndFinish(WorldOptions{}); });
  EXPECT_NE(e3.find("L_KNEE_P"), std::string::npos) << e3;
  EXPECT_NE(e3.find("Euler"), std::string::npos) << e3;
  WorldOptions implicit;
  implicit.integrator = Integrator::Implicit;
  EXPECT_EQ(errorOf([&] { loadAndFinish(implicit); }), "(no error)");
  // The robot's own servos pass.
  d = test_robot::description();
  EXPECT_EQ(errorOf([&] { loadAndFinish(WorldOptions{}); }), "(no error)");

  WorldOptions o;
  o.timestep_s = 0.0;
  EXPECT_NE(errorOf([&] { buildWorld(test_robot::description(), o); }).find("timestep_s"),
            std::string::npos);

  // A sole frame outside the foot below the F/T frame cannot carry the foot's load.
  d = test_robot::description();
  d.sole_frames.right = "imu";
  const std::string e2 = errorOf([&] { buildWorld(d, WorldOptions{}); });
  EXPECT_NE(e2.find("imu"), std::string::npos) << e2;
}

// The feet touch the ground through the description's sole rectangle whatever the URDF's
// foot collisions are: a foot with none, and one with a mesh (a package:// file that is not
// here), each stand on a box of the sole rectangle whose bottom face is the sole frame.
TEST(World, FeetStandOnTheSoleRectangleWhateverTheirUrdfCollisions) {
  std::string urdf = test_robot::urdf();
  const std::string box = "<collision><origin xyz=\"0.01 0 -0.038\"/><geometry><box size=\"0.224 0.13 0.03\"/></geometry></collision>";
  const auto right = urdf.rfind(box);
  ASSERT_NE(right, std::string::npos);
  urdf.erase(right, box.size());
  const auto left = urdf.find(box);
  ASSERT_NE(left, std::string::npos);
  urdf.replace(left, box.size(),
               "<collision><geometry><mesh filename=\"package://nowhere/foot.stl\"/></geometry></collision>");
  const RobotDescription d = test_robot::description();
  const WorldModel w = buildWorldFromUrdfString(urdf, "edited.urdf", d, WorldOptions{});
  LoadedModel lm;
  std::string err;
  load(w, lm, err);
  ASSERT_NE(lm.m, nullptr) << err;
  mjData* data = mj_makeData(lm.m);
  mj_forward(lm.m, data);
  for (const char* sole : {"l_sole", "r_sole"}) {
    const int g = mj_name2id(lm.m, mjOBJ_GEOM, (std::string(sole) + "_sole").c_str());
    ASSERT_GE(g, 0) << sole;
    EXPECT_EQ(lm.m->geom_type[g], mjGEOM_BOX);
    EXPECT_EQ(std::string(mj_id2name(lm.m, mjOBJ_BODY, lm.m->geom_bodyid[g])), sole);
    EXPECT_DOUBLE_EQ(lm.m->geom_size[3 * g], d.sole.half_length_m);
    EXPECT_DOUBLE_EQ(lm.m->geom_size[3 * g + 1], d.sole.half_width_m);
    // Its bottom face centre is the sole frame origin.
    const int site = mj_name2id(lm.m, mjOBJ_SITE, sole);
    ASSERT_GE(site, 0);
    Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(data->geom_xmat + 9 * g);
    const Eigen::Vector3d bottom = Eigen::Map<const Eigen::Vector3d>(data->geom_xpos + 3 * g) -
                                   lm.m->geom_size[3 * g + 2] * R.col(2);
    EXPECT_LT((bottom - Eigen::Map<const Eigen::Vector3d>(data->site_xpos + 3 * site)).norm(), 1e-12);
  }
  mj_deleteData(data);
}

}  // namespace
}  // namespace softwalk::sim
