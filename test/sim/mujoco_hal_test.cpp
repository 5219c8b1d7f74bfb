// The MuJoCo HAL: sensors obey the HAL's sign conventions on a robot standing still away
// from the origin and yawed, lockstep timing, determinism, command limits, lifecycle
// errors, MuJoCo messages never reaching MUJOCO_LOG.TXT. Also measures the real-time
// factor of standing.
#include "softwalk/sim/mujoco_hal.hpp"

#include "softwalk/config.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace softwalk::sim::test_robot {
// Defined in world_test.cpp (same test binary).
std::string urdf();
double totalMassKg();
RobotDescription description();
}  // namespace softwalk::sim::test_robot

namespace softwalk::hal {
namespace {

constexpr double kG = 9.81;

/// Controller joint order deliberately different from the URDF's: right leg, chest, left leg.
std::vector<std::string> controllerJointOrder(const RobotDescription& d) {
  std::vector<std::string> names = d.leg_joints[index(Side::Right)];
  names.emplace_back("CHEST_P");
  for (const auto& j : d.leg_joints[index(Side::Left)]) names.push_back(j);
  return names;
}

HalDescription halDescription(const RobotDescription& d, std::vector<std::string> joints) {
  HalDescription h;
  h.joint_names = std::move(joints);
  h.ft_sensor_frames = {d.ft_sensor_frames.left, d.ft_sensor_frames.right};
  h.imu_frame = d.imu_frame;
  h.control_period_s = 0.005;
  return h;
}

Eigen::VectorXd halfSitting(const RobotDescription& d, const std::vector<std::string>& joints) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints.size()));
  for (size_t i = 0; i < joints.size(); ++i)
    for (const auto& [name, value] : d.half_sitting)
      if (name == joints[i]) q[static_cast<Eigen::Index>(i)] = value;
  return q;
}

/// Away from the origin and yawed.
Eigen::Isometry3d offsetBasePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(1.3, -0.7, 0.8);
  pose.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

Eigen::Matrix3d siteRotation(const mjModel* m, const mjData* d, const std::string& site) {
  const int id = mj_name2id(m, mjOBJ_SITE, site.c_str());
  EXPECT_GE(id, 0) << site;
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * std::max(id, 0));
}

Eigen::Vector3d sitePosition(const mjModel* m, const mjData* d, const std::string& site) {
  const int id = std::max(mj_name2id(m, mjOBJ_SITE, site.c_str()), 0);
  return Eigen::Vector3d(d->site_xpos[3 * id], d->site_xpos[3 * id + 1], d->site_xpos[3 * id + 2]);
}

/// A HAL configured and activated with the robot standing in half-sitting at offsetBasePose().
struct StandingRobot {
  RobotDescription desc;
  std::vector<std::string> joints;
  MujocoHal hal;
  RobotState state;
  JointCommand desired;
  JointCommand applied;

  explicit StandingRobot(RobotDescription d, std::vector<std::string> j, sim::WorldOptions w = {})
      : desc(std::move(d)), joints(std::move(j)), hal(MujocoHalOptions{desc, w, 0.1, {}}) {}

  void start() {
    ASSERT_EQ(hal.init(halDescription(desc, joints)), HalStatus::Ok) << hal.lastError();
    ASSERT_EQ(hal.configure(), HalStatus::Ok) << hal.lastError();
    ASSERT_EQ(hal.setInitialStateOnGround(offsetBasePose(), halfSitting(desc, joints)), HalStatus::Ok)
        << hal.lastError();
    ASSERT_EQ(hal.activate(), HalStatus::Ok) << hal.lastError();
    const int n = static_cast<int>(joints.size());
    state.resize(n, 2);
    desired.resize(n);
    applied.resize(n);
    desired.position = halfSitting(desc, joints);
  }

  void run(int ticks) {
    for (int k = 0; k < ticks; ++k) {
      ASSERT_EQ(hal.read(state), HalStatus::Ok) << hal.lastError();
      ASSERT_EQ(hal.write(desired, applied), HalStatus::Ok) << hal.lastError();
    }
    ASSERT_EQ(hal.read(state), HalStatus::Ok) << hal.lastError();
  }
};

bool isBelow(const mjModel* m, int body, int ancestor) {
  for (int b = body; b > 0; b = m->body_parentid[b])
    if (b == ancestor) return true;
  return false;
}

void expectStandingEquilibrium(StandingRobot& r) {
  const mjModel* m = r.hal.model();
  const mjData* d = r.hal.data();
  const double total_mass = m->body_subtreemass[mj_name2id(m, mjOBJ_BODY, r.hal.world().root_body.c_str())];
  const RobotDescription& desc = r.desc;

  // Sensor F/T forces, rotated to world with MuJoCo's own site orientation.
  Eigen::Vector3d ft_sum_world = Eigen::Vector3d::Zero();
  double mass_below_sensors = 0.0;
  SimGroundTruth truth;
  r.hal.groundTruth(truth);
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    const std::string& frame = desc.ft_sensor_frames[s];
    const std::string& sensor_body = r.hal.world().ft_sensor_body[k];
    const double m_below = m->body_subtreemass[mj_name2id(m, mjOBJ_BODY, sensor_body.c_str())];
    EXPECT_NEAR(m_below, r.hal.world().mass_below_ft_kg[k], 1e-9);
    const int sensor_body_id = mj_name2id(m, mjOBJ_BODY, sensor_body.c_str());
    mass_below_sensors += m_below;
    const Eigen::Matrix3d R_world_sensor = siteRotation(m, d, frame);
    const Eigen::Vector3d f_world = R_world_sensor * r.state.force_torque[k].force_sensor;
    ft_sum_world += f_world;
    // Each sensor carries what the ground pushes on its foot minus the foot's own weight.
    const Eigen::Vector3d expected = truth.contact_force_world[k] - Eigen::Vector3d(0, 0, m_below * kG);
    EXPECT_LT((f_world - expected).norm(), 0.02 * total_mass * kG) << frame;
    EXPECT_GT(f_world.z(), 0.2 * total_mass * kG) << frame << ": each foot carries weight";
    EXPECT_GT(truth.contact_count[k], 0) << frame;

    // Torque about the sensor origin: moment of the ground forces on the foot and of the
    // foot's weight (the foot is static), computed here from MuJoCo's contacts directly.
    const Eigen::Vector3d p_sensor = sitePosition(m, d, frame);
    Eigen::Vector3d moment_world = Eigen::Vector3d::Zero();
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      const bool on1 = isBelow(m, m->geom_bodyid[con.geom1], sensor_body_id);
      const bool on2 = isBelow(m, m->geom_bodyid[con.geom2], sensor_body_id);
      if (!on1 && !on2) continue;
      double f6[6];
      mj_contactForce(m, d, c, f6);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> frame_rows(con.frame);
      Eigen::Vector3d f = frame_rows.transpose() * Eigen::Vector3d(f6[0], f6[1], f6[2]);
      if (on1) f = -f;
      moment_world += (Eigen::Vector3d(con.pos[0], con.pos[1], con.pos[2]) - p_sensor).cross(f);
    }
    for (int b = 0; b < m->nbody; ++b) {
      if (!isBelow(m, b, sensor_body_id) || m->body_mass[b] <= 0) continue;
      const Eigen::Vector3d com(d->xipos[3 * b], d->xipos[3 * b + 1], d->xipos[3 * b + 2]);
      moment_world += (com - p_sensor).cross(Eigen::Vector3d(0, 0, -m->body_mass[b] * kG));
    }
    const Eigen::Vector3d t_world = R_world_sensor * r.state.force_torque[k].torque_sensor;
    EXPECT_LT((t_world - moment_world).norm(), 0.02) << frame << " torque " << t_world.transpose()
                                                    << " expected " << moment_world.transpose();
  }
  const double expected_fz = (total_mass - mass_below_sensors) * kG;
  EXPECT_NEAR(ft_sum_world.z(), expected_fz, 0.02 * expected_fz);
  EXPECT_LT(ft_sum_world.head<2>().norm(), 0.02 * expected_fz);
  // The ground carries the whole robot.
  const Eigen::Vector3d contact_sum = truth.contact_force_world[0] + truth.contact_force_world[1];
  EXPECT_NEAR(contact_sum.z(), total_mass * kG, 0.02 * total_mass * kG);

  // IMU: specific force +g up in world, orientation as MuJoCo's site, no rotation.
  const Eigen::Matrix3d R_world_imu = siteRotation(m, d, desc.imu_frame);
  EXPECT_LT((r.state.imu.orientation_world_imu.toRotationMatrix() - R_world_imu).norm(), 1e-9);
  const Eigen::Vector3d acc_world = R_world_imu * r.state.imu.linear_acceleration_imu;
  EXPECT_NEAR(acc_world.z(), kG, 0.02 * kG);
  EXPECT_LT(acc_world.head<2>().norm(), 0.02 * kG);
  // Still settling slowly after 1 s (contact softness), but no motion to speak of.
  EXPECT_LT(r.state.imu.angular_velocity_imu.norm(), 0.05);
  EXPECT_TRUE(r.state.imu.valid);

  // Standing still where it was put, soles flat on the ground.
  EXPECT_NEAR(truth.base_pose_world.translation().x(), offsetBasePose().translation().x(), 0.01);
  EXPECT_NEAR(truth.base_pose_world.translation().y(), offsetBasePose().translation().y(), 0.01);
  EXPECT_LT(truth.com_vel_world.norm(), 0.03);
  for (Side s : kSides) {
    const auto& sole = truth.sole_pose_world[static_cast<size_t>(index(s))];
    EXPECT_NEAR(sole.translation().z(), 0.0, 0.003);
    EXPECT_GT(sole.linear()(2, 2), std::cos(0.01));
  }
  // Encoders report the held posture.
  const Eigen::VectorXd q_hs = halfSitting(desc, r.joints);
  EXPECT_LT((r.state.joint_position - q_hs).cwiseAbs().maxCoeff(), 0.02);
}

TEST(MujocoHal, StandingSensorsObeyTheHalConventions) {
  const RobotDescription d = sim::test_robot::description();
  StandingRobot r(d, controllerJointOrder(d));
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.run(200));  // 1 s
  expectStandingEquilibrium(r);
  EXPECT_EQ(r.hal.warningCount(), 0) << r.hal.lastWarning();
}

TEST(MujocoHal, StandingHrp4) {
  const std::string yaml = std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml";
  ASSERT_TRUE(std::filesystem::exists(yaml)) << yaml << " must be in the tree";
  RobotDescription d;
  try {
    d = loadRobotDescription(yaml);
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  std::vector<std::string> joints = d.leg_joints[1];
  for (const auto& j : d.leg_joints[0]) joints.push_back(j);
  StandingRobot r(d, joints);
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.run(200));
  expectStandingEquilibrium(r);
  const mjModel* m = r.hal.model();
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_NO_FATAL_FAILURE(r.run(1000));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ RTF      ] HRP-4 (%d DOF) standing, 1 ms physics, 5 ms control: %.1fx real time\n",
              m->nv - 6, 5.0 / wall);
}

TEST(MujocoHal, EulerStepLimitOnHrp4) {
  // The Euler check runs on the compiled robot (its mass matrix at half-sitting): HRP-4's
  // servos pass at 1 ms and 2.5 ms (2 b + a = 0.93, 2.37 <= 3) and stand still at 2.5 ms on
  // soft soles; at 5 ms the hips' kd is explicit beyond the bound and configure() says so,
  // unless kd is joint damping (ServoDamping::Joint).
  const std::string yaml = std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml";
  ASSERT_TRUE(std::filesystem::exists(yaml)) << yaml << " must be in the tree";
  const RobotDescription d = loadRobotDescription(yaml);
  std::vector<std::string> joints = d.leg_joints[1];
  for (const auto& j : d.leg_joints[0]) joints.push_back(j);
  sim::WorldOptions w;
  w.sole = sim::SoleKind::SoftPads;
  w.terrain = sim::TerrainKind::Gravel;
  w.timestep_s = 0.0025;
  StandingRobot r(d, joints, w);
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.run(600));  // 3 s: the sway of the drop onto the soles has settled
  SimGroundTruth t;
  r.hal.groundTruth(t);
  EXPECT_LT(t.com_vel_world.norm(), 0.01);
  EXPECT_NEAR(t.contact_force_world[0].z() + t.contact_force_world[1].z(),
              r.hal.model()->body_subtreemass[1] * kG, 0.01 * r.hal.model()->body_subtreemass[1] * kG);
  w.timestep_s = 0.005;
  MujocoHal coarse(MujocoHalOptions{d, w, 0.1, {}});
  ASSERT_EQ(coarse.init(halDescription(d, joints)), HalStatus::Ok) << coarse.lastError();
  EXPECT_EQ(coarse.configure(), HalStatus::Error);
  EXPECT_NE(std::string(coarse.lastError()).find("Euler"), std::string::npos) << coarse.lastError();
  EXPECT_NE(std::string(coarse.lastError()).find("HIP"), std::string::npos) << coarse.lastError();
  // With kd as joint damping (implicit) only kp is explicit: 5 ms passes, and stands.
  w.servo_damping = sim::ServoDamping::Joint;
  StandingRobot joint(d, joints, w);
  ASSERT_NO_FATAL_FAILURE(joint.start());
  ASSERT_NO_FATAL_FAILURE(joint.run(600));
  joint.hal.groundTruth(t);
  EXPECT_LT(t.com_vel_world.norm(), 0.01);
  EXPECT_NEAR(t.contact_force_world[0].z() + t.contact_force_world[1].z(),
              joint.hal.model()->body_subtreemass[1] * kG, 0.01 * joint.hal.model()->body_subtreemass[1] * kG);
}

TEST(MujocoHal, RaisedGroundIsWhereTheRobotIsPlaced) {
  const RobotDescription d = sim::test_robot::description();
  sim::WorldOptions w;
  w.flat.height_m = 0.3;
  StandingRobot r(d, controllerJointOrder(d), w);
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.run(100));
  SimGroundTruth truth;
  r.hal.groundTruth(truth);
  for (Side s : kSides)
    EXPECT_NEAR(truth.sole_pose_world[static_cast<size_t>(index(s))].translation().z(), 0.3, 0.003);
  const double weight = sim::test_robot::totalMassKg() * kG;
  EXPECT_NEAR((truth.contact_force_world[0] + truth.contact_force_world[1]).z(), weight, 0.02 * weight);
}

TEST(MujocoHal, LockstepClock) {
  const RobotDescription d = sim::test_robot::description();
  StandingRobot r(d, controllerJointOrder(d));
  ASSERT_NO_FATAL_FAILURE(r.start());
  const int64_t t0 = r.hal.clock().nowNs();
  EXPECT_EQ(t0, 0);
  EXPECT_EQ(r.hal.substeps(), 5);
  const int n = 137;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
    EXPECT_EQ(r.state.stamp_ns, t0 + k * 5'000'000LL);
    ASSERT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok);
  }
  EXPECT_EQ(r.hal.clock().nowNs() - t0, n * 5'000'000LL);
  EXPECT_EQ(r.hal.physicsSteps(), n * 5);
  EXPECT_NEAR(r.hal.data()->time, n * 0.005, 1e-9);
  ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.state.force_torque[0].stamp_ns, n * 5'000'000LL);
  EXPECT_EQ(r.state.joint_stamp_ns[3], n * 5'000'000LL);
}

TEST(MujocoHal, DeterministicBitForBit) {
  const RobotDescription d = sim::test_robot::description();
  auto run = [&](std::vector<double>& qpos) {
    StandingRobot r(d, controllerJointOrder(d));
    ASSERT_NO_FATAL_FAILURE(r.start());
    const Eigen::VectorXd q0 = r.desired.position;
    for (int k = 0; k < 150; ++k) {
      const double t = 0.005 * k;
      r.desired.position = q0;
      r.desired.position[2] += 0.1 * std::sin(6.0 * t);  // right hip pitch
      r.desired.position[3] += 0.15 * std::sin(6.0 * t);  // right knee
      r.desired.velocity_ff[3] = 0.9 * std::cos(6.0 * t);
      ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
      ASSERT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok);
    }
    qpos.assign(r.hal.data()->qpos, r.hal.data()->qpos + r.hal.model()->nq);
    qpos.insert(qpos.end(), r.hal.data()->qvel, r.hal.data()->qvel + r.hal.model()->nv);
  };
  std::vector<double> a, b;
  run(a);
  run(b);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

void appliedCommandRespectsLimits(const sim::WorldOptions& w) {
  const RobotDescription d = sim::test_robot::description();
  const auto joints = controllerJointOrder(d);
  StandingRobot r(d, joints, w);
  ASSERT_NO_FATAL_FAILURE(r.start());
  const auto at = [&](const std::string& name) {
    return static_cast<Eigen::Index>(std::find(joints.begin(), joints.end(), name) - joints.begin());
  };
  r.desired.position[at("R_KNEE_P")] = -1.0;       // below 0.012
  r.desired.position[at("L_HIP_P")] = 2.0;         // above 0.419
  r.desired.position[at("L_ANKLE_R")] = 0.1;       // inside the range: unchanged
  r.desired.torque_ff[at("R_ANKLE_R")] = 500.0;    // effort 42.1
  r.desired.velocity_ff[at("CHEST_P")] = -40.0;    // velocity limit 3
  ASSERT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok) << r.hal.lastError();
  EXPECT_DOUBLE_EQ(r.applied.position[at("R_KNEE_P")], 0.012);
  EXPECT_DOUBLE_EQ(r.applied.position[at("L_HIP_P")], 0.419);
  EXPECT_DOUBLE_EQ(r.applied.position[at("L_ANKLE_R")], 0.1);
  EXPECT_DOUBLE_EQ(r.applied.torque_ff[at("R_ANKLE_R")], 42.1);
  EXPECT_DOUBLE_EQ(r.applied.velocity_ff[at("CHEST_P")], -3.0);
  EXPECT_EQ(r.applied.mode, ServoMode::Position);
  // The servo torque itself never exceeds the effort (huge position error on the knee).
  ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
  EXPECT_LE(std::abs(r.state.joint_torque[at("R_KNEE_P")]), 243.0 + 1e-9);
  EXPECT_NEAR(std::abs(r.state.joint_torque[at("R_KNEE_P")]), 243.0, 1e-6);

  // Wrong sizes and non-finite values are refused, not applied.
  JointCommand bad;
  bad.resize(3);
  EXPECT_EQ(r.hal.write(bad, r.applied), HalStatus::Error);
}

TEST(MujocoHal, AppliedCommandRespectsLimits) { appliedCommandRespectsLimits(sim::WorldOptions{}); }

// The servos' kd as joint damping (implicit in the Euler step): the same limits, the servo
// torque (actuator less kd qd) still bounded by the effort as a whole.
TEST(MujocoHal, AppliedCommandRespectsLimitsWithJointDamping) {
  sim::WorldOptions w;
  w.servo_damping = sim::ServoDamping::Joint;
  appliedCommandRespectsLimits(w);
}

void servoModes(const sim::WorldOptions& w) {
  const RobotDescription d = sim::test_robot::description();
  const auto joints = controllerJointOrder(d);
  StandingRobot r(d, joints, w);
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.run(20));
  // Zero-torque damping: the servo torque is -kd * qd on every joint.
  r.desired.mode = ServoMode::ZeroTorqueDamping;
  for (int k = 0; k < 10; ++k) ASSERT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok);
  ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
  // actuator_force is from the last physics step's velocity: compare with MuJoCo's own.
  const mjData* dat = r.hal.data();
  for (Eigen::Index i = 0; i < r.state.joint_torque.size(); ++i) {
    const int a = mj_name2id(r.hal.model(), mjOBJ_ACTUATOR, joints[static_cast<size_t>(i)].c_str());
    const double kd = d.servoFor(joints[static_cast<size_t>(i)]).kd_Nms_per_rad;
    const int dof = r.hal.model()->jnt_dofadr[r.hal.model()->actuator_trnid[2 * a]];
    EXPECT_NEAR(r.state.joint_torque[i], -kd * dat->qvel[dof], 1e-6 * (1 + kd));
  }
  // Off: no torque at all, and the robot sinks.
  SimGroundTruth before, after;
  r.hal.groundTruth(before);
  r.desired.mode = ServoMode::Off;
  for (int k = 0; k < 40; ++k) ASSERT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok);
  ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
  EXPECT_LT(r.state.joint_torque.cwiseAbs().maxCoeff(), 1e-12);
  r.hal.groundTruth(after);
  EXPECT_LT(after.com_pos_world.z(), before.com_pos_world.z() - 0.02);
  // DampedHold from Off holds where the joints are: the applied target is the measured q.
  r.desired.mode = ServoMode::DampedHold;
  ASSERT_EQ(r.hal.read(r.state), HalStatus::Ok);
  const Eigen::VectorXd q_now = r.state.joint_position;
  ASSERT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok);
  EXPECT_LT((r.applied.position - q_now).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(r.applied.mode, ServoMode::DampedHold);
}

TEST(MujocoHal, ServoModes) { servoModes(sim::WorldOptions{}); }

TEST(MujocoHal, ServoModesWithJointDamping) {
  sim::WorldOptions w;
  w.servo_damping = sim::ServoDamping::Joint;
  servoModes(w);
}

TEST(MujocoHal, CommandsOnlyASubsetOfJoints) {
  // Legs only: the chest holds its initial (half-sitting) position by itself.
  const RobotDescription d = sim::test_robot::description();
  std::vector<std::string> legs = d.leg_joints[0];
  for (const auto& j : d.leg_joints[1]) legs.push_back(j);
  StandingRobot r(d, legs);
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.run(100));
  const mjModel* m = r.hal.model();
  const int chest = mj_name2id(m, mjOBJ_JOINT, "CHEST_P");
  EXPECT_NEAR(r.hal.data()->qpos[m->jnt_qposadr[chest]], 8.0 * M_PI / 180.0, 0.01);
}

TEST(MujocoHal, InitRejectsBadDescriptions) {
  const RobotDescription d = sim::test_robot::description();
  {
    MujocoHal hal(MujocoHalOptions{d, {}, 0.1, {}});
    auto h = halDescription(d, {"R_HIP_Y", "R_KNEE_PITCH"});
    EXPECT_EQ(hal.init(h), HalStatus::Error);
    EXPECT_NE(std::string(hal.lastError()).find("\"R_KNEE_PITCH\""), std::string::npos) << hal.lastError();
    EXPECT_EQ(hal.lifecycleState(), LifecycleState::Unconfigured);
  }
  {
    MujocoHal hal(MujocoHalOptions{d, {}, 0.1, {}});
    auto h = halDescription(d, controllerJointOrder(d));
    h.control_period_s = 0.0055;
    EXPECT_EQ(hal.init(h), HalStatus::Error);
    EXPECT_NE(std::string(hal.lastError()).find("multiple of the physics step"), std::string::npos)
        << hal.lastError();
  }
  {
    MujocoHal hal(MujocoHalOptions{d, {}, 0.1, {}});
    auto h = halDescription(d, controllerJointOrder(d));
    h.ft_sensor_frames = {"l_ankle_ft", "r_foot"};
    EXPECT_EQ(hal.init(h), HalStatus::Error);
    EXPECT_NE(std::string(hal.lastError()).find("\"r_foot\""), std::string::npos) << hal.lastError();
  }
  {
    MujocoHal hal(MujocoHalOptions{d, {}, 0.1, {}});
    auto h = halDescription(d, controllerJointOrder(d));
    h.imu_frame = "chest";
    EXPECT_EQ(hal.init(h), HalStatus::Error);
    EXPECT_NE(std::string(hal.lastError()).find("IMU"), std::string::npos) << hal.lastError();
  }
  {
    // Lifecycle order is enforced.
    MujocoHal hal(MujocoHalOptions{d, {}, 0.1, {}});
    EXPECT_EQ(hal.configure(), HalStatus::Error);
    JointCommand c;
    EXPECT_EQ(hal.write(c, c), HalStatus::Error);
  }
}

std::string urdfWithMasslessMovingLink() {
  std::string u = sim::test_robot::urdf();
  // Make the right hip roll link massless: MuJoCo refuses moving bodies without mass.
  const std::string link = "<link name=\"r_hip_r_link\">";
  const auto start = u.find(link);
  const auto end = u.find("</link>", start);
  u.replace(start, end + 7 - start, "<link name=\"r_hip_r_link\"/>");
  return u;
}

TEST(MujocoHal, MujocoMessagesNeverReachTheLogFile) {
  namespace fs = std::filesystem;
  const fs::path log = fs::current_path() / "MUJOCO_LOG.TXT";
  const bool existed_before = fs::exists(log);

  // A model MuJoCo rejects: the load error becomes a configure() error.
  const fs::path dir = fs::temp_directory_path() / "softwalk_hal_bad_urdf";
  fs::create_directories(dir);
  const fs::path urdf = dir / "bad.urdf";
  std::ofstream(urdf) << urdfWithMasslessMovingLink();
  RobotDescription d = sim::test_robot::description();
  d.urdf_path = urdf.string();
  MujocoHal hal(MujocoHalOptions{d, {}, 0.1, {}});
  ASSERT_EQ(hal.init(halDescription(d, controllerJointOrder(d))), HalStatus::Ok) << hal.lastError();
  EXPECT_EQ(hal.configure(), HalStatus::Error);
  EXPECT_NE(std::string(hal.lastError()).find("MuJoCo rejected"), std::string::npos) << hal.lastError();
  EXPECT_NE(std::string(hal.lastError()).find("mass"), std::string::npos) << hal.lastError();

  // Warnings and errors go to our handlers; an error outside a HAL call is an exception.
  mju_warning("softwalk test warning");
  EXPECT_THROW(mju_error("softwalk test error"), std::runtime_error);

  if (!existed_before) {
    EXPECT_FALSE(fs::exists(log));
  }
}

// MuJoCo calls mjcb_control inside every physics step: a way to raise messages from deep
// inside mj_step, as a real MuJoCo failure would.
void warnFromInsideStep(const mjModel*, mjData*) { mju_warning("softwalk injected warning"); }
void failFromInsideStep(const mjModel*, mjData*) { mju_error("softwalk injected error"); }

TEST(MujocoHal, MessagesFromInsideThePhysicsStep) {
  const RobotDescription d = sim::test_robot::description();
  StandingRobot r(d, controllerJointOrder(d));
  ASSERT_NO_FATAL_FAILURE(r.start());
  const int before = r.hal.warningCount();
  mjcb_control = warnFromInsideStep;
  const HalStatus warned = r.hal.write(r.desired, r.applied);
  mjcb_control = nullptr;
  EXPECT_EQ(warned, HalStatus::Ok);
  EXPECT_GT(r.hal.warningCount(), before);
  EXPECT_NE(std::string(r.hal.lastWarning()).find("softwalk injected warning"), std::string::npos);

  // An error inside mj_step neither aborts nor continues: write() reports it, and the
  // simulation stays failed until configured again.
  mjcb_control = failFromInsideStep;
  const HalStatus failed = r.hal.write(r.desired, r.applied);
  mjcb_control = nullptr;
  EXPECT_EQ(failed, HalStatus::Error);
  EXPECT_NE(std::string(r.hal.lastError()).find("softwalk injected error"), std::string::npos)
      << r.hal.lastError();
  EXPECT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Error);
  EXPECT_EQ(r.hal.deactivate(), HalStatus::Ok);
  ASSERT_EQ(r.hal.configure(), HalStatus::Ok) << r.hal.lastError();
  ASSERT_EQ(r.hal.activate(), HalStatus::Ok) << r.hal.lastError();
  EXPECT_EQ(r.hal.write(r.desired, r.applied), HalStatus::Ok) << r.hal.lastError();
  EXPECT_STREQ(r.hal.lastError(), "");
}

/// Runs `ticks` of standing with the given noise and returns the F/T z force and the first
/// joint's position as read, per tick.
std::vector<double> noisyReadings(const sim::SensorNoiseOptions& noise, int ticks, std::vector<double>* truth_fz = nullptr) {
  const RobotDescription d = sim::test_robot::description();
  const std::vector<std::string> joints = controllerJointOrder(d);
  MujocoHal hal(MujocoHalOptions{d, {}, 0.1, noise});
  EXPECT_EQ(hal.init(halDescription(d, joints)), HalStatus::Ok) << hal.lastError();
  EXPECT_EQ(hal.configure(), HalStatus::Ok) << hal.lastError();
  EXPECT_EQ(hal.setInitialStateOnGround(offsetBasePose(), halfSitting(d, joints)), HalStatus::Ok);
  EXPECT_EQ(hal.activate(), HalStatus::Ok);
  RobotState state;
  state.resize(static_cast<int>(joints.size()), 2);
  JointCommand cmd, applied;
  cmd.resize(static_cast<int>(joints.size()));
  applied.resize(static_cast<int>(joints.size()));
  cmd.position = halfSitting(d, joints);
  std::vector<double> out;
  for (int k = 0; k < ticks; ++k) {
    EXPECT_EQ(hal.read(state), HalStatus::Ok);
    out.push_back(state.force_torque[0].force_sensor.z());
    out.push_back(state.joint_position[0]);
    out.push_back(state.imu.angular_velocity_imu.x());
    if (truth_fz) {
      const mjtNum* f = hal.data()->sensordata + hal.model()->sensor_adr[mj_name2id(
                                                     hal.model(), mjOBJ_SENSOR,
                                                     sim::forceSensorName(d.ft_sensor_frames.left).c_str())];
      truth_fz->push_back(-f[2]);
    }
    EXPECT_EQ(hal.write(cmd, applied), HalStatus::Ok);
  }
  return out;
}

TEST(MujocoHal, SeededSensorNoiseAndBias) {
  sim::SensorNoiseOptions noise;
  noise.seed = 42;
  noise.ft_force_std_N = 2.0;
  noise.ft_force_bias_std_N = 5.0;
  noise.joint_position_std_rad = 1e-3;
  noise.imu_gyro_std_radps = 0.01;
  noise.imu_gyro_bias_std_radps = 0.02;
  const int ticks = 400;
  std::vector<double> truth;
  const std::vector<double> a = noisyReadings(noise, ticks, &truth);
  const std::vector<double> b = noisyReadings(noise, ticks);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0) << "same seed, other readings";
  sim::SensorNoiseOptions other = noise;
  other.seed = 43;
  const std::vector<double> c = noisyReadings(other, ticks);
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(double)), 0);
  // The F/T error is a held bias plus white noise of the requested spread (the physics is
  // the same in every run: noise only enters what read() reports).
  double mean = 0.0, var = 0.0;
  for (int k = 0; k < ticks; ++k) mean += a[3 * static_cast<size_t>(k)] - truth[static_cast<size_t>(k)];
  mean /= ticks;
  for (int k = 0; k < ticks; ++k) {
    const double e = a[3 * static_cast<size_t>(k)] - truth[static_cast<size_t>(k)] - mean;
    var += e * e;
  }
  EXPECT_NEAR(std::sqrt(var / (ticks - 1)), noise.ft_force_std_N, 0.15 * noise.ft_force_std_N);
  EXPECT_GT(std::abs(mean), 0.1);  // a bias was drawn (|N(0, 5)| > 0.1 but for bad luck)
  EXPECT_LT(std::abs(mean), 4 * noise.ft_force_bias_std_N);
  // Off by default: readings are the physics.
  std::vector<double> truth_off;
  const std::vector<double> off = noisyReadings(sim::SensorNoiseOptions{}, 50, &truth_off);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(off[3 * static_cast<size_t>(k)], truth_off[static_cast<size_t>(k)]);
}

TEST(MujocoHal, RealTimeFactorStanding) {
  const RobotDescription d = sim::test_robot::description();
  StandingRobot r(d, controllerJointOrder(d));
  ASSERT_NO_FATAL_FAILURE(r.start());
  const int ticks = 1000;  // 5 s simulated
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_NO_FATAL_FAILURE(r.run(ticks));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rtf = ticks * 0.005 / wall;
  std::printf("[ RTF      ] standing, 1 ms physics, 5 ms control: %.1fx real time (%.3f s wall for "
              "%.1f s simulated)\n",
              rtf, wall, ticks * 0.005);
  RecordProperty("real_time_factor", std::to_string(rtf));
  EXPECT_GT(rtf, 1.0);
}

}  // namespace
}  // namespace softwalk::hal
