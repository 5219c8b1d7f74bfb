// The estimator on HRP-4 simulated by MuJoCo (MujocoHal), against the simulator's ground
// truth: the robot is placed far from the origin and yawed, stands, then sways its pelvis
// sideways (hip and ankle roll, the feet stay flat) while squatting a little, for 6 s, in
// double support. Every tick the estimate (from the HAL's encoders, IMU and F/T sensors
// only) is compared with MuJoCo's base pose, COM position and velocity, per-foot ground
// forces, and the CoPs and ZMP computed here from MuJoCo's contact points and forces.
//
// Stated bounds (max over the run after the first 0.25 s), the same for rigid and soft
// soles: COM position 3 mm, COM velocity 1 cm/s (both the Jacobian and the finite-difference
// velocity, 20 Hz filter), base orientation 0.1 deg, base position 3 mm, ZMP 2 mm, per-foot
// CoP 2 mm, per-foot force 2 N. Measured (max): rigid 0.25 mm, 0.26 cm/s, 0.005 deg,
// 0.25 mm, 0.11 mm, 0.12 mm, 0.09 N; soft 1.1 mm, 0.43 cm/s, 0.022 deg, 1.1 mm, 0.61 mm,
// 0.69 mm, 0.40 N (the foam's compression is what the flat-ground anchor does not see).
// The motion moves the ZMP by several centimetres and the COM at up to ~10 cm/s, so a sign
// or frame error (mirrored moment transfer, CoP in the wrong frame, wrong base yaw) breaks
// them by an order of magnitude.
#include "softwalk/estimator.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/sim/mujoco_hal.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace softwalk {
namespace {

constexpr double kDt = 0.005;

struct Bounds {
  double com_pos_m = 0.003;
  double com_vel_mps = 0.01;
  double base_rot_rad = 0.1 * M_PI / 180.0;
  double base_pos_m = 0.003;
  double zmp_m = 0.002;
  double cop_m = 0.002;
  double force_N = 2.0;
};

bool isBelow(const mjModel* m, int body, int ancestor) {
  for (int b = body; b > 0; b = m->body_parentid[b])
    if (b == ancestor) return true;
  return false;
}

/// A wrench summed about a local point.
struct LocalWrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  ///< about `point`
  Eigen::Vector3d point = Eigen::Vector3d::Zero();

  /// Point of the horizontal plane z = h about which the horizontal moment vanishes.
  Eigen::Vector3d zmpOnPlane(double h) const {
    const double dz = point.z() - h;
    const double dy = (dz * force.y() - moment.x()) / force.z();
    const double dx = (moment.y() + dz * force.x()) / force.z();
    return Eigen::Vector3d(point.x() - dx, point.y() - dy, h);
  }
};

/// Ground contact forces on the subtree of `foot_body` from MuJoCo's contacts (force on the
/// foot, world frame), summed about `point`.
LocalWrench contactWrench(const mjModel* m, const mjData* d, int foot_body, const Eigen::Vector3d& point) {
  LocalWrench w;
  w.point = point;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    const bool on1 = isBelow(m, m->geom_bodyid[con.geom1], foot_body);
    const bool on2 = isBelow(m, m->geom_bodyid[con.geom2], foot_body);
    if (on1 == on2) continue;
    mjtNum f6[6];
    mj_contactForce(m, d, c, f6);
    // Contact frame rows: normal, then the tangents; the force is the one geom1 exerts on geom2.
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> frame(con.frame);
    Eigen::Vector3d f = frame.transpose() * Eigen::Vector3d(f6[0], f6[1], f6[2]);
    if (on1) f = -f;
    const Eigen::Vector3d p(con.pos[0], con.pos[1], con.pos[2]);
    w.force += f;
    w.moment += (p - point).cross(f);
    // Torsional/rolling friction torques (condim > 3) act as pure moments.
    Eigen::Vector3d tau = frame.transpose() * Eigen::Vector3d(f6[3], f6[4], f6[5]);
    if (on1) tau = -tau;
    w.moment += tau;
  }
  return w;
}

struct Stats {
  double max = 0.0;
  double sum = 0.0;
  int n = 0;
  void add(double e) {
    max = std::max(max, e);
    sum += e;
    ++n;
  }
  double mean() const { return n > 0 ? sum / n : 0.0; }
};

void runSway(const sim::WorldOptions& world, const Bounds& bounds, const char* label) {
  const RobotDescription robot = loadRobotDescription(SOFTWALK_CONFIG_DIR "/robots/hrp4/robot.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {robot.ft_sensor_frames.left, robot.ft_sensor_frames.right};
  desc.imu_frame = robot.imu_frame;
  desc.control_period_s = kDt;
  hal::MujocoHalOptions options;
  options.robot = robot;
  options.world = world;
  hal::MujocoHal hal(options);
  ASSERT_EQ(hal.init(desc), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.configure(), hal::HalStatus::Ok) << hal.lastError();
  Eigen::Isometry3d base_start = Eigen::Isometry3d::Identity();
  base_start.translation() = Eigen::Vector3d(61.7, -79.2, 0.8);  // ~100 m from the origin
  base_start.linear() = Eigen::AngleAxisd(2.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::VectorXd q_half = halfSittingPosture(model, robot);
  ASSERT_EQ(hal.setInitialStateOnGround(base_start, q_half), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.activate(), hal::HalStatus::Ok) << hal.lastError();

  // The initial stance as the controller would give it: the feet as placed.
  hal::SimGroundTruth truth;
  hal.groundTruth(truth);
  Estimator est;
  est.init(model, robot, {}, truth.sole_pose_world[0], truth.sole_pose_world[1]);
  EstimatorConfig fd_config;
  fd_config.com_velocity_source = ComVelocitySource::FiniteDifference;
  Estimator est_fd;
  est_fd.init(model, robot, fd_config, truth.sole_pose_world[0], truth.sole_pose_world[1]);

  const int n = model.numJoints();
  hal::RobotState state;
  state.resize(n, 2);
  hal::JointCommand desired, applied;
  desired.resize(n);
  applied.resize(n);
  desired.position = q_half;
  const auto joint = [&](const char* name) { return model.jointIndex(name); };
  const int hip_r[2] = {joint("L_HIP_R"), joint("R_HIP_R")};
  const int ankle_r[2] = {joint("L_ANKLE_R"), joint("R_ANKLE_R")};
  const int hip_p[2] = {joint("L_HIP_P"), joint("R_HIP_P")};
  const int knee[2] = {joint("L_KNEE_P"), joint("R_KNEE_P")};
  const int ankle_p[2] = {joint("L_ANKLE_P"), joint("R_ANKLE_P")};

  const mjModel* m = hal.model();
  const mjData* d = hal.data();
  int foot_body[2];
  for (int k = 0; k < 2; ++k)
    foot_body[k] = mj_name2id(m, mjOBJ_BODY, hal.world().ft_sensor_body[static_cast<size_t>(k)].c_str());

  Stats com_pos, com_vel, com_vel_fd, base_rot, base_pos, zmp, cop, force;
  double zmp_y_min = 1e9, zmp_y_max = -1e9, com_speed_max = 0.0;
  const double duration_s = 6.0;
  const int ticks = static_cast<int>(duration_s / kDt);
  for (int tick = 0; tick < ticks; ++tick) {
    ASSERT_EQ(hal.read(state), hal::HalStatus::Ok) << hal.lastError();
    ASSERT_TRUE(est.update(state, StancePhase::DoubleSupport)) << "tick " << tick;
    ASSERT_TRUE(est_fd.update(state, StancePhase::DoubleSupport));
    const EstimatorOutput& out = est.output();
    hal.groundTruth(truth);

    const double t = tick * kDt;
    if (t >= 0.25) {
      com_pos.add((out.com_pos_world - truth.com_pos_world).norm());
      com_vel.add((out.com_vel_world - truth.com_vel_world).norm());
      com_vel_fd.add((est_fd.output().com_vel_world - truth.com_vel_world).norm());
      base_rot.add(Eigen::AngleAxisd(out.base_pose_world.linear().transpose() *
                                     truth.base_pose_world.linear()).angle());
      base_pos.add((out.base_pose_world.translation() - truth.base_pose_world.translation()).norm());
      com_speed_max = std::max(com_speed_max, truth.com_vel_world.norm());
      // True ZMP and CoPs from MuJoCo's contacts, about local points.
      const Eigen::Vector3d mid = 0.5 * (truth.sole_pose_world[0].translation() +
                                         truth.sole_pose_world[1].translation());
      LocalWrench net;
      net.point = mid;
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d sole = truth.sole_pose_world[static_cast<size_t>(k)].translation();
        const LocalWrench w = contactWrench(m, d, foot_body[k], sole);
        const FootEstimate& foot = out.foot[static_cast<size_t>(k)];
        EXPECT_TRUE(foot.contact && foot.anchor && foot.cop_valid) << "tick " << tick;
        force.add((foot.force_world - w.force).norm());
        // Sole plane ~ horizontal here: the CoP on the horizontal plane through the sole.
        cop.add((foot.cop_world - w.zmpOnPlane(foot.cop_world.z())).norm());
        net.force += w.force;
        net.moment += w.moment + (sole - mid).cross(w.force);
      }
      ASSERT_TRUE(out.zmp_valid);
      const Eigen::Vector3d zmp_true = net.zmpOnPlane(out.ground_height_world);
      zmp.add((out.zmp_world - zmp_true).norm());
      // Lateral ZMP excursion in the feet's frame (to show the motion is not trivial).
      const Eigen::Vector3d lateral = truth.base_pose_world.linear().col(1);
      const double y = (zmp_true - mid).dot(lateral);
      zmp_y_min = std::min(zmp_y_min, y);
      zmp_y_max = std::max(zmp_y_max, y);
    }

    // Scripted motion: after 0.5 s, a lateral sway (0.4 Hz) and a slow squat (0.25 Hz),
    // ramped in over 1 s.
    const double ts = std::max(0.0, t - 0.5);
    const double ramp = std::min(1.0, ts / 1.0);
    const double sway = ramp * 0.06 * std::sin(2.0 * M_PI * 0.4 * ts);
    const double squat = ramp * 0.12 * 0.5 * (1.0 - std::cos(2.0 * M_PI * 0.25 * ts));
    desired.position = q_half;
    for (int k = 0; k < 2; ++k) {
      desired.position[hip_r[k]] += sway;
      desired.position[ankle_r[k]] -= sway;
      desired.position[hip_p[k]] -= squat;
      desired.position[knee[k]] += 2.0 * squat;
      desired.position[ankle_p[k]] -= squat;
    }
    ASSERT_EQ(hal.write(desired, applied), hal::HalStatus::Ok) << hal.lastError();
  }

  std::printf("[ ESTIMATE ] %s: max (mean) errors over %d ticks: COM %.2f (%.2f) mm, COM vel %.2f "
              "(%.2f) cm/s [finite difference %.2f (%.2f)], base rot %.3f (%.3f) deg, base pos "
              "%.2f (%.2f) mm, ZMP %.2f (%.2f) mm, CoP %.2f (%.2f) mm, force %.2f (%.2f) N; true "
              "lateral ZMP range %.1f cm, max COM speed %.1f cm/s\n",
              label, com_pos.n, 1e3 * com_pos.max, 1e3 * com_pos.mean(), 1e2 * com_vel.max,
              1e2 * com_vel.mean(), 1e2 * com_vel_fd.max, 1e2 * com_vel_fd.mean(),
              base_rot.max * 180.0 / M_PI, base_rot.mean() * 180.0 / M_PI, 1e3 * base_pos.max,
              1e3 * base_pos.mean(), 1e3 * zmp.max, 1e3 * zmp.mean(), 1e3 * cop.max,
              1e3 * cop.mean(), force.max, force.mean(), 1e2 * (zmp_y_max - zmp_y_min),
              1e2 * com_speed_max);
  // The motion must be large enough for the bounds to mean something.
  EXPECT_GT(zmp_y_max - zmp_y_min, 0.04);
  EXPECT_GT(com_speed_max, 0.05);
  EXPECT_LT(com_pos.max, bounds.com_pos_m);
  EXPECT_LT(com_vel.max, bounds.com_vel_mps);
  EXPECT_LT(com_vel_fd.max, bounds.com_vel_mps);
  EXPECT_LT(base_rot.max, bounds.base_rot_rad);
  EXPECT_LT(base_pos.max, bounds.base_pos_m);
  EXPECT_LT(zmp.max, bounds.zmp_m);
  EXPECT_LT(cop.max, bounds.cop_m);
  EXPECT_LT(force.max, bounds.force_N);
}

TEST(EstimatorSim, TracksMujocoDuringASwayAndSquatOnRigidSoles) {
  runSway(sim::WorldOptions{}, Bounds{}, "rigid soles");
}

TEST(EstimatorSim, TracksMujocoDuringASwayAndSquatOnSoftSoles) {
  sim::WorldOptions world;
  world.sole = sim::SoleKind::SoftPads;
  runSway(world, Bounds{}, "soft soles");
}

}  // namespace
}  // namespace softwalk
