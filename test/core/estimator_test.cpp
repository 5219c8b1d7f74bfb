// The estimator against synthetic sensor data: a known configuration of HRP-4 far from the
// world origin, yawed and tilted, gives the IMU orientation (forward kinematics) and, with
// known ground wrenches at known CoPs, the F/T readings (moment transfer to the sensor
// frames, plus the foot's weight the sensor carries). The estimator must recover the base,
// the COM, the per-foot forces and CoPs and the ZMP exactly; its contact detector, anchor
// logic and input validation are checked on the same data.
#include "softwalk/estimator.hpp"

#include "softwalk/config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace softwalk {
namespace {

constexpr double kTol = 1e-9;
constexpr double kG = 9.81;
constexpr int64_t kTick = 5'000'000;  // 5 ms

Eigen::Matrix3d rotationZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

double headingOf(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

double rotationDistance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

/// A ground wrench on one foot: force (world axes) applied at a CoP on the sole plane, given
/// in sole coordinates, plus a torsion about the sole normal.
struct GroundWrench {
  Eigen::Vector3d force_world = Eigen::Vector3d::Zero();
  double cop_x_sole = 0.0;
  double cop_y_sole = 0.0;
  double torsion_Nm = 0.0;
};

struct Hrp4 {
  RobotDescription robot = loadRobotDescription(SOFTWALK_CONFIG_DIR "/robots/hrp4/robot.yaml");
  KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
  KinematicData data{model};

  int frame(const std::string& name) const {
    const int f = model.frameIndex(name);
    EXPECT_GE(f, 0) << name;
    return f;
  }
  int sole(Side s) const { return frame(robot.sole_frames[s]); }
  int sensor(Side s) const { return frame(robot.ft_sensor_frames[s]); }
  /// The foot link (the rigid body below the ankle F/T sensor in the URDF).
  int footLink(Side s) const { return frame(s == Side::Left ? "L_FOOT_LINK" : "R_FOOT_LINK"); }

  /// Half-sitting plus a deterministic perturbation of every joint (feet not flat, not at
  /// the same height).
  Eigen::VectorXd posture(double amplitude = 0.04) const {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model.numJoints());
    for (const auto& [name, value] : robot.half_sitting) q[model.jointIndex(name)] = value;
    for (int j = 0; j < model.numJoints(); ++j) q[j] += amplitude * std::sin(1.7 * j + 0.3);
    return q;
  }
};

/// About 100 m from the origin, yawed by `yaw` and tilted.
Eigen::Isometry3d farBase(double yaw = 2.4) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(83.2, -56.9, 0.74);
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-0.07, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

/// The true state of the robot and what its sensors read.
struct Scene {
  Hrp4& hrp4;
  Eigen::Isometry3d base_pose_world;
  Eigen::VectorXd q;
  Eigen::VectorXd qdot;
  Eigen::Vector3d base_ang_vel_world = Eigen::Vector3d::Zero();
  std::array<GroundWrench, 2> wrench{};
  int64_t stamp_ns = 1'000'000'000;

  Scene(Hrp4& h, const Eigen::Isometry3d& base, const Eigen::VectorXd& joints)
      : hrp4(h), base_pose_world(base), q(joints), qdot(Eigen::VectorXd::Zero(joints.size())) {
    // Both feet loaded, CoPs off centre, torsions: nothing is symmetric.
    wrench[0] = {Eigen::Vector3d(12.0, -7.0, 210.0), 0.031, -0.012, 0.8};
    wrench[1] = {Eigen::Vector3d(-5.0, 9.0, 160.0), -0.043, 0.021, -0.5};
    fk();
  }

  void fk() { ASSERT_TRUE(forwardKinematics(hrp4.model, hrp4.data, base_pose_world, q)); }
  const Eigen::Isometry3d& pose(int frame) const { return framePose(hrp4.data, frame); }
  Eigen::Isometry3d solePose(Side s) const { return pose(hrp4.sole(s)); }
  Eigen::Vector3d copWorld(Side s) const {
    const GroundWrench& w = wrench[static_cast<size_t>(index(s))];
    return solePose(s) * Eigen::Vector3d(w.cop_x_sole, w.cop_y_sole, 0.0);
  }
  /// Sets the sole-normal component of a foot's ground force, keeping its shear in sole axes.
  void setNormalForce(Side s, double fn) {
    GroundWrench& w = wrench[static_cast<size_t>(index(s))];
    const Eigen::Matrix3d R = solePose(s).linear();
    Eigen::Vector3d f_sole = R.transpose() * w.force_world;
    f_sole.z() = fn;
    f_sole.x() = 0.03 * fn;
    f_sole.y() = -0.02 * fn;
    w.force_world = R * f_sole;
  }

  /// The sensor readings of this scene, the generalized velocity of the base chosen so that
  /// the left sole origin does not move.
  hal::RobotState read() {
    fk();
    const KinematicModel& model = hrp4.model;
    hal::RobotState st;
    st.resize(model.numJoints(), 2);
    st.stamp_ns = stamp_ns;
    st.joint_position = q;
    st.joint_velocity = qdot;
    st.joint_valid.setConstant(true);
    st.joint_stamp_ns.setConstant(stamp_ns);
    const Eigen::Matrix3d R_world_imu = pose(hrp4.frame(hrp4.robot.imu_frame)).linear();
    st.imu.orientation_world_imu = Eigen::Quaterniond(R_world_imu);
    st.imu.angular_velocity_imu = R_world_imu.transpose() * base_ang_vel_world;
    st.imu.linear_acceleration_imu = R_world_imu.transpose() * Eigen::Vector3d(0, 0, kG);
    st.imu.stamp_ns = stamp_ns;
    st.imu.valid = true;
    for (Side s : kSides) {
      const auto k = static_cast<size_t>(index(s));
      const GroundWrench& w = wrench[k];
      const Eigen::Isometry3d X_sensor = pose(hrp4.sensor(s));
      const Eigen::Vector3d p_sensor = X_sensor.translation();
      const Eigen::Vector3d normal = solePose(s).linear().col(2);
      // The foot link's weight, from its own mass and COM (not the estimator's rule).
      const int foot = hrp4.footLink(s);
      const Eigen::Vector3d weight(0.0, 0.0, -model.frameMass(foot) * kG);
      const Eigen::Vector3d c_foot = pose(foot) * model.frameComLocal(foot);
      // Static foot: sensor wrench (environment on robot) = ground + foot weight.
      const Eigen::Vector3d force_world = w.force_world + weight;
      const Eigen::Vector3d moment_world = (copWorld(s) - p_sensor).cross(w.force_world) +
                                           w.torsion_Nm * normal + (c_foot - p_sensor).cross(weight);
      st.force_torque[k].force_sensor = X_sensor.linear().transpose() * force_world;
      st.force_torque[k].torque_sensor = X_sensor.linear().transpose() * moment_world;
      st.force_torque[k].stamp_ns = stamp_ns;
      st.force_torque[k].valid = true;
    }
    return st;
  }

  /// The ZMP of the two ground wrenches on the horizontal plane z = h, computed about the
  /// left CoP (a local point) by solving for the point of zero horizontal moment.
  Eigen::Vector3d zmp(double h) const {
    const Eigen::Vector3d p0 = copWorld(Side::Left);
    Eigen::Vector3d F = Eigen::Vector3d::Zero();
    Eigen::Vector3d M0 = Eigen::Vector3d::Zero();
    for (Side s : kSides) {
      const GroundWrench& w = wrench[static_cast<size_t>(index(s))];
      F += w.force_world;
      M0 += (copWorld(s) - p0).cross(w.force_world) + w.torsion_Nm * solePose(s).linear().col(2);
    }
    // M(z) = M0 + (p0 - z) x F with d = p0 - z: horizontal components zero.
    const double dz = p0.z() - h;
    const double dy = (dz * F.y() - M0.x()) / F.z();
    const double dx = (M0.y() + dz * F.x()) / F.z();
    return Eigen::Vector3d(p0.x() - dx, p0.y() - dy, h);
  }

  void advance() { stamp_ns += kTick; }
};

void expectPose(const Eigen::Isometry3d& actual, const Eigen::Isometry3d& expected, double tol,
                const char* what) {
  EXPECT_LT((actual.translation() - expected.translation()).norm(), tol)
      << what << ": " << actual.translation().transpose() << " vs " << expected.translation().transpose();
  EXPECT_LT(rotationDistance(actual.linear(), expected.linear()), tol) << what;
}

Estimator makeEstimator(Hrp4& hrp4, const Scene& scene, EstimatorConfig config = {},
                        const Eigen::Vector3d& right_anchor_error = Eigen::Vector3d::Zero()) {
  Estimator est;
  Eigen::Isometry3d right = scene.solePose(Side::Right);
  right.translation() += right_anchor_error;
  est.init(hrp4.model, hrp4.robot, config, scene.solePose(Side::Left), right);
  return est;
}

TEST(Estimator, RecoversBaseComForcesCopsAndZmpFarFromTheOriginYawedAndTilted) {
  Hrp4 hrp4;
  for (const double yaw : {2.4, 3.13, -1.0}) {
    SCOPED_TRACE(yaw);
    Scene scene(hrp4, farBase(yaw), hrp4.posture());
    ASSERT_GT(scene.base_pose_world.translation().norm(), 99.0);
    // Not coplanar: the feet are at different heights and tilted, so the ZMP needs the full
    // moment transfer (lipm_walking_controller's DSP ZMP bug).
    ASSERT_GT(std::abs(scene.solePose(Side::Left).translation().z() -
                       scene.solePose(Side::Right).translation().z()), 0.005);
    Estimator est = makeEstimator(hrp4, scene);
    ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
    const EstimatorOutput& out = est.output();
    EXPECT_TRUE(out.kinematics_valid && out.imu_valid && out.zmp_valid && out.has_estimate);
    expectPose(out.base_pose_world, scene.base_pose_world, kTol, "base");
    EXPECT_LT((out.com_pos_world - centerOfMass(hrp4.data)).norm(), kTol);
    const double h = 0.5 * (scene.solePose(Side::Left).translation().z() +
                            scene.solePose(Side::Right).translation().z());
    EXPECT_NEAR(out.ground_height_world, h, kTol);
    for (Side s : kSides) {
      SCOPED_TRACE(toString(s));
      const FootEstimate& foot = out[s];
      const GroundWrench& w = scene.wrench[static_cast<size_t>(index(s))];
      const Eigen::Isometry3d X_sole = scene.solePose(s);
      expectPose(foot.sole_pose_world, X_sole, kTol, "sole");
      EXPECT_LT((foot.force_world - w.force_world).norm(), kTol);
      EXPECT_LT((foot.force_sole - X_sole.linear().transpose() * w.force_world).norm(), kTol);
      EXPECT_NEAR(foot.normal_force_N, (X_sole.linear().transpose() * w.force_world).z(), kTol);
      EXPECT_LT((foot.cop_sole - Eigen::Vector3d(w.cop_x_sole, w.cop_y_sole, 0.0)).norm(), kTol);
      EXPECT_LT((foot.cop_world - scene.copWorld(s)).norm(), kTol);
      // The moment about the sole origin in sole axes: CoP lever arm plus the torsion.
      const Eigen::Vector3d m_sole_expected =
          Eigen::Vector3d(w.cop_x_sole, w.cop_y_sole, 0.0).cross(X_sole.linear().transpose() * w.force_world) +
          Eigen::Vector3d(0.0, 0.0, w.torsion_Nm);
      EXPECT_LT((foot.moment_sole - m_sole_expected).norm(), kTol);
      EXPECT_TRUE(foot.ft_valid && foot.cop_valid && foot.contact && foot.anchor && foot.expected_contact);
      EXPECT_GT(foot.anchor_weight, 0.3);
      EXPECT_NEAR(est.massBelowSensorKg(s), hrp4.model.frameMass(hrp4.footLink(s)), 1e-12);
    }
    EXPECT_LT((out.zmp_world - scene.zmp(h)).norm(), kTol)
        << out.zmp_world.transpose() << " vs " << scene.zmp(h).transpose();
    EXPECT_LT((out.net_force_world - scene.wrench[0].force_world - scene.wrench[1].force_world).norm(), kTol);
  }
}

TEST(Estimator, WithoutFootWeightCompensationTheSensorsFootWeightShows) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  EstimatorConfig config;
  config.compensate_foot_weight = false;
  Estimator est = makeEstimator(hrp4, scene, config);
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
  for (Side s : kSides) {
    const double foot_weight = hrp4.model.frameMass(hrp4.footLink(s)) * kG;
    EXPECT_NEAR(est.output()[s].force_world.z(),
                scene.wrench[static_cast<size_t>(index(s))].force_world.z() - foot_weight, kTol);
    EXPECT_EQ(est.massBelowSensorKg(s), 0.0);
  }
}

TEST(Estimator, VelocitiesOfABaseMovingAboutAStillSupportFoot) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  for (int j = 0; j < hrp4.model.numJoints(); ++j) scene.qdot[j] = 0.3 * std::cos(0.9 * j);
  scene.base_ang_vel_world = Eigen::Vector3d(0.2, -0.1, 0.15);
  scene.setNormalForce(Side::Right, 0.0);  // swinging
  // The scene does not move between the two ticks below although its gyro reads a rate:
  // the anchors' yaw, which ignores the gyro, keeps the base where the scene has it.
  EstimatorConfig config;
  config.yaw_source = YawSource::Anchor;
  Estimator est = makeEstimator(hrp4, scene, config);
  ASSERT_TRUE(est.update(scene.read(), StancePhase::LeftSupport));
  const EstimatorOutput& out = est.output();

  // True velocity: the base linear velocity that keeps the left sole origin still.
  Eigen::VectorXd v = Eigen::VectorXd::Zero(hrp4.model.nv());
  v.segment<3>(3) = scene.base_ang_vel_world;
  v.tail(hrp4.model.numJoints()) = scene.qdot;
  Eigen::Matrix<double, 6, 1> sole_vel;
  ASSERT_TRUE(frameVelocity(hrp4.model, hrp4.data, hrp4.sole(Side::Left), v, sole_vel));
  v.head<3>() = -sole_vel.head<3>();
  Eigen::Vector3d com_vel;
  ASSERT_TRUE(comVelocity(hrp4.model, hrp4.data, v, com_vel));
  ASSERT_TRUE(frameVelocity(hrp4.model, hrp4.data, hrp4.sole(Side::Left), v, sole_vel));
  ASSERT_LT(sole_vel.head<3>().norm(), 1e-12);

  EXPECT_TRUE(out[Side::Left].anchor);
  EXPECT_FALSE(out[Side::Right].anchor);
  EXPECT_FALSE(out[Side::Right].contact);
  EXPECT_LT((out.base_lin_vel_world - v.head<3>()).norm(), kTol);
  EXPECT_LT((out.base_ang_vel_world - scene.base_ang_vel_world).norm(), kTol);
  EXPECT_LT((out.com_vel_raw_world - com_vel).norm(), kTol);
  EXPECT_LT((out.com_vel_world - com_vel).norm(), kTol);  // the filter starts at the first sample
  EXPECT_GT(com_vel.norm(), 0.05);

  // The low-pass: a velocity step is followed with the configured time constant.
  const EstimatorConfig& c = est.config();
  scene.qdot *= 2.0;
  scene.base_ang_vel_world *= 2.0;
  scene.advance();
  ASSERT_TRUE(est.update(scene.read(), StancePhase::LeftSupport));
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * c.com_velocity_cutoff_hz * c.control_period_s);
  EXPECT_LT((out.com_vel_raw_world - 2.0 * com_vel).norm(), kTol);
  EXPECT_LT((out.com_vel_world - (com_vel + alpha * com_vel)).norm(), kTol);
}

TEST(Estimator, ImuYawDriftIsRemovedByTheFootAnchors) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  const double drift = 0.4;
  for (const YawSource source : {YawSource::Anchor, YawSource::Imu}) {
    EstimatorConfig config;
    config.yaw_source = source;
    Estimator est = makeEstimator(hrp4, scene, config);
    hal::RobotState st = scene.read();
    st.imu.orientation_world_imu = Eigen::Quaterniond(rotationZ(drift)) * st.imu.orientation_world_imu;
    ASSERT_TRUE(est.update(st, StancePhase::DoubleSupport));
    const EstimatorOutput& out = est.output();
    // Roll and pitch come from the IMU either way: the world vertical seen from the base.
    EXPECT_LT((out.base_pose_world.linear().transpose().col(2) -
               scene.base_pose_world.linear().transpose().col(2)).norm(), kTol);
    const double yaw_error = std::remainder(
        headingOf(out.base_pose_world.linear()) - headingOf(scene.base_pose_world.linear()), 2.0 * M_PI);
    if (source == YawSource::Anchor) {
      expectPose(out.base_pose_world, scene.base_pose_world, kTol, "base");
      EXPECT_LT((out.zmp_world - scene.zmp(out.ground_height_world)).norm(), kTol);
    } else {
      EXPECT_NEAR(yaw_error, drift, kTol);
    }
  }
}

// A stance sole that twists while loaded (a soft sole on stones) turns the whole robot about
// the vertical through it. The anchors cannot see it: their heading is the foot's at
// touchdown. The gyro does, and the foot that lands next is anchored where it truly is.
TEST(Estimator, GyroYawFollowsATwistingStanceSoleThatTheAnchorsMiss) {
  Hrp4 hrp4;
  const double twist = 0.02;  // rad, over 100 ticks
  const int ticks = 100;
  const double rate = twist / (ticks * 5e-3);
  const double imu_yaw_offset = 0.4;  // the IMU's own yaw is wrong: Gyro never uses it
  for (const double bias : {0.0, 1e-3}) {
    for (const YawSource source : {YawSource::Anchor, YawSource::Gyro}) {
      SCOPED_TRACE(testing::Message() << "bias " << bias << (source == YawSource::Gyro ? " gyro" : " anchor"));
      Scene scene(hrp4, farBase(), hrp4.posture());
      const Eigen::Isometry3d base0 = scene.base_pose_world;
      const Eigen::Vector3d pivot = scene.solePose(Side::Left).translation();
      EstimatorConfig config;
      config.yaw_source = source;
      Estimator est = makeEstimator(hrp4, scene, config);
      const EstimatorOutput& out = est.output();
      const auto read = [&] {
        hal::RobotState st = scene.read();
        const Eigen::Matrix3d R_world_imu = st.imu.orientation_world_imu.toRotationMatrix();
        st.imu.angular_velocity_imu += R_world_imu.transpose() * Eigen::Vector3d(0.0, 0.0, bias);
        st.imu.orientation_world_imu = Eigen::Quaterniond(rotationZ(imu_yaw_offset) * R_world_imu);
        return st;
      };
      ASSERT_TRUE(est.update(read(), StancePhase::LeftSupport));
      expectPose(out.base_pose_world, scene.base_pose_world, kTol, "first tick");
      scene.base_ang_vel_world = Eigen::Vector3d(0.0, 0.0, rate);
      for (int k = 1; k <= ticks; ++k) {
        scene.advance();
        Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
        turn.linear() = rotationZ(rate * k * 5e-3);
        turn.translation() = pivot - turn.linear() * pivot;
        scene.base_pose_world = turn * base0;
        ASSERT_TRUE(est.update(read(), StancePhase::LeftSupport));
      }
      const double drift = bias * ticks * 5e-3;  // the bias integrated
      const double yaw_error = std::remainder(
          headingOf(out.base_pose_world.linear()) - headingOf(scene.base_pose_world.linear()), 2.0 * M_PI);
      EXPECT_NEAR(yaw_error, source == YawSource::Gyro ? drift : -twist, 1e-9);
      // Roll and pitch are the IMU's either way.
      EXPECT_LT((out.base_pose_world.linear().transpose().col(2) -
                 scene.base_pose_world.linear().transpose().col(2)).norm(), kTol);
      // The left sole origin stays on its anchor: the base turned about it. Its anchor's
      // heading is the sole's as estimated with Gyro (the foot is commanded where it is),
      // its touch-down heading with Anchor.
      EXPECT_LT((out[Side::Left].sole_pose_world.translation() - pivot).norm(), 1e-9);
      const double left_anchor_heading = headingOf(out[Side::Left].anchor_pose_world.linear());
      EXPECT_NEAR(std::remainder(left_anchor_heading - headingOf(scene.solePose(Side::Left).linear()), 2.0 * M_PI),
                  source == YawSource::Gyro ? drift : -twist, 1e-9);
      // The right foot lands: its anchor is its true pose with Gyro (the bias aside), the
      // true pose turned back by the twist about the left sole with Anchor.
      scene.base_ang_vel_world.setZero();
      scene.advance();
      ASSERT_TRUE(est.update(read(), StancePhase::DoubleSupport));
      ASSERT_TRUE(out[Side::Right].anchor);
      const Eigen::Vector3d right = scene.solePose(Side::Right).translation();
      const double lever = (right - pivot).head<2>().norm();
      const double anchor_heading_error = std::remainder(
          headingOf(out[Side::Right].anchor_pose_world.linear()) - headingOf(scene.solePose(Side::Right).linear()),
          2.0 * M_PI);
      const double position_error = (out[Side::Right].anchor_pose_world.translation() - right).head<2>().norm();
      if (source == YawSource::Gyro) {
        const double drift_at_touchdown = bias * (ticks + 1) * 5e-3;
        EXPECT_NEAR(anchor_heading_error, drift_at_touchdown, 1e-9);
        EXPECT_NEAR(position_error, 2.0 * lever * std::sin(0.5 * drift_at_touchdown), 1e-9);
      } else {
        EXPECT_NEAR(anchor_heading_error, -twist, 1e-9);
        EXPECT_NEAR(position_error, 2.0 * lever * std::sin(0.5 * twist), 1e-9);
      }
    }
  }
}

// Standing still, the gyro heading is pulled to the anchors' and the gyro's bias about the
// vertical is learnt; walking, the learnt bias is taken out and the heading holds.
TEST(Estimator, GyroBiasIsLearntWhileStandingAndRemovedWhileWalking) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  const double bias = 2e-3;  // rad/s about the world vertical
  EstimatorConfig config;
  ASSERT_EQ(config.yaw_source, YawSource::Gyro);
  config.gyro_heading_time_constant_s = 0.5;
  const double tau = config.gyro_heading_time_constant_s;
  Estimator est = makeEstimator(hrp4, scene, config);
  const EstimatorOutput& out = est.output();
  const auto read = [&] {
    hal::RobotState st = scene.read();
    st.imu.angular_velocity_imu +=
        st.imu.orientation_world_imu.toRotationMatrix().transpose() * Eigen::Vector3d(0.0, 0.0, bias);
    return st;
  };
  const auto yawError = [&] {
    return std::remainder(headingOf(out.base_pose_world.linear()) - headingOf(scene.base_pose_world.linear()),
                          2.0 * M_PI);
  };
  const int stand_ticks = static_cast<int>(12.0 * tau / 5e-3);
  double worst = 0.0;
  for (int k = 0; k < stand_ticks; ++k, scene.advance()) {
    ASSERT_TRUE(est.update(read(), StancePhase::DoubleSupport, std::numeric_limits<double>::quiet_NaN(), true));
    worst = std::max(worst, std::abs(yawError()));
  }
  // Critically damped at 1 / tau: the heading error peaks near bias * tau / e, then decays.
  EXPECT_LT(worst, bias * tau);
  EXPECT_NEAR(out.gyro_bias_z_radps, bias, 1e-3 * bias);
  EXPECT_LT(std::abs(yawError()), 1e-3 * bias * tau);
  // Walking (feet not still): the gyro alone; 2 s without turning, the heading holds.
  const double start = yawError();
  for (int k = 0; k < 400; ++k) {
    scene.advance();
    ASSERT_TRUE(est.update(read(), StancePhase::LeftSupport));
  }
  EXPECT_NEAR(out.gyro_bias_z_radps, bias, 1e-3 * bias);
  EXPECT_LT(std::abs(yawError() - start), 1e-3 * bias * 2.0);
  // Without the standing phase the bias is not learnt: the heading drifts by bias * t.
  Estimator raw = makeEstimator(hrp4, scene, config);
  ASSERT_TRUE(raw.update(read(), StancePhase::LeftSupport));
  for (int k = 0; k < 400; ++k) {
    scene.advance();
    ASSERT_TRUE(raw.update(read(), StancePhase::LeftSupport));
  }
  EXPECT_NEAR(std::remainder(headingOf(raw.output().base_pose_world.linear()) -
                                 headingOf(scene.base_pose_world.linear()), 2.0 * M_PI),
              bias * 400 * 5e-3, 1e-9);
  EXPECT_EQ(raw.output().gyro_bias_z_radps, 0.0);
}

TEST(Estimator, AFootTheWpgSwingsIsNeverAnAnchorAndIsReanchoredAtTouchdown) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  // The right anchor is 5 cm off: any use of it shows in the base position.
  const Eigen::Vector3d anchor_error(0.05, -0.03, 0.0);
  Estimator est = makeEstimator(hrp4, scene, {}, anchor_error);
  const EstimatorOutput& out = est.output();

  // Both loaded, but the WPG swings the right foot: the left alone places the base.
  ASSERT_TRUE(est.update(scene.read(), StancePhase::LeftSupport));
  expectPose(out.base_pose_world, scene.base_pose_world, kTol, "base");
  EXPECT_TRUE(out[Side::Right].contact);
  EXPECT_FALSE(out[Side::Right].expected_contact);
  EXPECT_FALSE(out[Side::Right].anchor);
  EXPECT_EQ(out[Side::Right].anchor_weight, 0.0);
  EXPECT_TRUE(out.contact_mismatch);
  EXPECT_FALSE(out.anchor_fallback);

  // Double support: the right foot is anchored where the estimate puts it now, on the flat
  // ground plane (terrain-blind); the base moves only by its weight times the height error.
  scene.advance();
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
  const double h = out.ground_height_world;
  const Eigen::Vector3d right_sole = scene.solePose(Side::Right).translation();
  EXPECT_LT((out[Side::Right].anchor_pose_world.translation() -
             Eigen::Vector3d(right_sole.x(), right_sole.y(), h)).norm(), kTol);
  EXPECT_NEAR(headingOf(out[Side::Right].anchor_pose_world.linear()),
              headingOf(scene.solePose(Side::Right).linear()), kTol);
  const double w_right = out[Side::Right].anchor_weight;
  EXPECT_GT(w_right, 0.2);
  const Eigen::Vector3d expected_base =
      scene.base_pose_world.translation() + w_right * Eigen::Vector3d(0.0, 0.0, h - right_sole.z());
  EXPECT_LT((out.base_pose_world.translation() - expected_base).norm(), kTol);
  EXPECT_FALSE(out.contact_mismatch);

  // The WPG's support foot reads unloaded: the loaded foot is used alone, flagged.
  scene.setNormalForce(Side::Left, 0.0);
  scene.advance();
  ASSERT_TRUE(est.update(scene.read(), StancePhase::LeftSupport));
  EXPECT_TRUE(out.anchor_fallback);
  EXPECT_TRUE(out[Side::Right].anchor);
  EXPECT_FALSE(out[Side::Left].anchor);
  EXPECT_EQ(out[Side::Right].anchor_weight, 1.0);
}

TEST(Estimator, PhaseBlendUsesTheWpgWeight) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  const Eigen::Vector3d anchor_error(0.04, 0.02, -0.01);
  EstimatorConfig config;
  config.anchor_blend = AnchorBlend::Phase;
  Estimator est = makeEstimator(hrp4, scene, config, anchor_error);
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport, 0.25));
  EXPECT_LT((est.output().base_pose_world.translation() -
             (scene.base_pose_world.translation() + 0.75 * anchor_error)).norm(), kTol);
  EXPECT_NEAR(est.output()[Side::Left].anchor_weight, 0.25, 1e-15);
  // NaN weight: the force ratio, max(0, F_n - on threshold) per foot.
  scene.advance();
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
  const double rl = est.output()[Side::Left].normal_force_N - config.contact_on_force_N;
  const double rr = est.output()[Side::Right].normal_force_N - config.contact_on_force_N;
  EXPECT_NEAR(est.output()[Side::Left].anchor_weight, rl / (rl + rr), 1e-12);
}

TEST(Estimator, ContactHysteresisAndMinimumForces) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  Estimator est = makeEstimator(hrp4, scene);
  const EstimatorOutput& out = est.output();
  const EstimatorConfig& c = est.config();
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
  struct Step {
    double fn;
    bool contact;
    bool cop_valid;
  };
  // Starts in contact (the initial stance); on at >= 50 N, off below 20 N, CoP from 15 N.
  const Step steps[] = {{30.0, true, true},   {19.0, false, true}, {10.0, false, false},
                        {45.0, false, true},  {49.9, false, true}, {50.0, true, true},
                        {21.0, true, true},   {19.9, false, true}, {0.0, false, false}};
  ASSERT_EQ(c.contact_on_force_N, 50.0);
  ASSERT_EQ(c.contact_off_force_N, 20.0);
  Eigen::Vector3d last_valid_cop_world = out[Side::Right].cop_world;
  for (const Step& step : steps) {
    SCOPED_TRACE(step.fn);
    scene.wrench[1].cop_x_sole = 0.001 * step.fn;  // a different CoP at every step
    scene.setNormalForce(Side::Right, step.fn);
    scene.advance();
    est.update(scene.read(), StancePhase::DoubleSupport);
    EXPECT_NEAR(out[Side::Right].normal_force_N, step.fn, 1e-9);
    EXPECT_EQ(out[Side::Right].contact, step.contact);
    EXPECT_EQ(out[Side::Right].anchor, step.contact);
    EXPECT_EQ(out[Side::Right].cop_valid, step.cop_valid);
    if (step.cop_valid) {
      EXPECT_LT((out[Side::Right].cop_world - scene.copWorld(Side::Right)).norm(), kTol);
      last_valid_cop_world = out[Side::Right].cop_world;
    } else {
      EXPECT_EQ(out[Side::Right].cop_world, last_valid_cop_world);  // held
    }
    // The base stays exact whichever feet anchor it (consistent anchors).
    EXPECT_LT((out.base_pose_world.translation() - scene.base_pose_world.translation()).norm(), 1e-9);
  }

  // Net vertical force below 30 N: the ZMP is undefined, the last value held and flagged.
  scene.setNormalForce(Side::Left, 100.0);
  scene.advance();
  est.update(scene.read(), StancePhase::DoubleSupport);
  ASSERT_TRUE(out.zmp_valid);
  const Eigen::Vector3d zmp_before = out.zmp_world;
  scene.setNormalForce(Side::Left, 14.0);
  scene.setNormalForce(Side::Right, 14.0);
  scene.advance();
  est.update(scene.read(), StancePhase::DoubleSupport);
  EXPECT_LT(out.net_force_world.z(), c.min_zmp_force_N);
  EXPECT_FALSE(out.zmp_valid);
  EXPECT_EQ(out.zmp_world, zmp_before);
  EXPECT_FALSE(out[Side::Left].cop_valid);
  // No foot loaded at all: the previous anchors are kept.
  EXPECT_TRUE(out.anchor_fallback);
  EXPECT_TRUE(out[Side::Left].anchor);
  EXPECT_LT((out.base_pose_world.translation() - scene.base_pose_world.translation()).norm(), 1e-9);
}

TEST(Estimator, InvalidStaleOrNonFiniteInputsAreHeldAndFlagged) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  Estimator never_initialized;
  EXPECT_FALSE(never_initialized.update(scene.read(), StancePhase::DoubleSupport));

  Estimator est = makeEstimator(hrp4, scene);
  const EstimatorOutput& out = est.output();
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
  const EstimatorOutput good = out;
  const double nan = std::numeric_limits<double>::quiet_NaN();

  // The robot moves (another posture) while a sensor is bad.
  Scene moved(hrp4, farBase(), hrp4.posture(0.05));
  const auto expectHeld = [&](const char* what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(out.base_pose_world.matrix(), good.base_pose_world.matrix());
    EXPECT_EQ(out.com_pos_world, good.com_pos_world);
    EXPECT_FALSE(out.kinematics_valid);
    EXPECT_FALSE(out.zmp_valid);
    EXPECT_EQ(out.zmp_world, good.zmp_world);
    EXPECT_TRUE(out.has_estimate);
  };
  {
    hal::RobotState st = moved.read();
    st.joint_position[3] = nan;
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    expectHeld("NaN joint position");
  }
  {
    hal::RobotState st = moved.read();
    st.joint_valid[7] = false;
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    expectHeld("joint flagged invalid");
  }
  {
    hal::RobotState st = moved.read();
    st.joint_velocity[0] = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    expectHeld("infinite joint velocity");
  }
  {
    hal::RobotState st = moved.read();
    st.joint_stamp_ns[2] -= 100'000'000;  // 100 ms old
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    expectHeld("stale joint");
  }
  {
    hal::RobotState st = moved.read();
    st.joint_position.resize(3);
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    expectHeld("wrong joint count");
  }
  // IMU unusable: the base orientation is held, the encoders still place the base.
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE(variant);
    hal::RobotState st = scene.read();
    if (variant == 0) st.imu.valid = false;
    if (variant == 1) st.imu.orientation_world_imu.coeffs()[2] = nan;
    if (variant == 2) st.imu.stamp_ns -= 60'000'000;
    st.imu.angular_velocity_imu.setConstant(5.0);  // garbage that must not be used
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    EXPECT_FALSE(out.imu_valid);
    EXPECT_TRUE(out.kinematics_valid);
    expectPose(out.base_pose_world, scene.base_pose_world, kTol, "base with held orientation");
    EXPECT_LT((out.base_ang_vel_world - good.base_ang_vel_world).norm(), 1e-12);
  }
  // F/T unusable on the left: its wrench and contact state are held; it is loaded, so the
  // net ZMP cannot be formed and is held too.
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE(variant);
    hal::RobotState st = scene.read();
    if (variant == 0) st.force_torque[0].valid = false;
    if (variant == 1) st.force_torque[0].torque_sensor.x() = nan;
    if (variant == 2) st.force_torque[0].stamp_ns -= 60'000'000;
    st.force_torque[0].force_sensor *= 3.0;  // garbage that must not be used
    EXPECT_FALSE(est.update(st, StancePhase::DoubleSupport));
    EXPECT_FALSE(out[Side::Left].ft_valid);
    EXPECT_FALSE(out[Side::Left].cop_valid);
    EXPECT_TRUE(out[Side::Left].contact);
    EXPECT_LT((out[Side::Left].force_sole - good[Side::Left].force_sole).norm(), 1e-12);
    EXPECT_EQ(out[Side::Left].cop_world, good[Side::Left].cop_world);
    EXPECT_TRUE(out[Side::Right].ft_valid);
    EXPECT_FALSE(out.zmp_valid);
    EXPECT_EQ(out.zmp_world, good.zmp_world);
  }
  // Everything valid again: exact again.
  ASSERT_TRUE(est.update(scene.read(), StancePhase::DoubleSupport));
  EXPECT_TRUE(out.kinematics_valid && out.imu_valid && out.zmp_valid);
  expectPose(out.base_pose_world, scene.base_pose_world, kTol, "recovered base");
  EXPECT_LT((out.com_pos_world - centerOfMass(hrp4.data)).norm(), kTol);
  EXPECT_LT((out.zmp_world - scene.zmp(out.ground_height_world)).norm(), kTol);
}

TEST(Estimator, TheBaseDoesNotJumpWhenTheSupportSwitches) {
  // Static robot; the right sole's true height differs from the flat ground plane (as a
  // soft sole or a kinematic error would make it), so the two feet disagree on the base
  // height by `gap`. A weight transfer left -> right with touchdown and lift-off must move
  // the base smoothly from one solution to the other.
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  const double h_left = scene.solePose(Side::Left).translation().z();
  const double h_right = scene.solePose(Side::Right).translation().z();
  Estimator est;
  Eigen::Isometry3d left = scene.solePose(Side::Left);
  Eigen::Isometry3d right = scene.solePose(Side::Right);
  right.translation().z() = h_left;  // the ground: flat at the left sole's height
  est.init(hrp4.model, hrp4.robot, {}, left, right);
  const double gap = h_left - h_right;
  ASSERT_GT(std::abs(gap), 0.005);
  const EstimatorOutput& out = est.output();

  const double weight_N = 370.0;
  const int ramp_ticks = 200;
  std::vector<Eigen::Vector3d> base;
  const auto tick = [&](StancePhase phase, double f_left, double f_right) {
    scene.setNormalForce(Side::Left, f_left);
    scene.setNormalForce(Side::Right, f_right);
    scene.advance();
    est.update(scene.read(), phase);
    base.push_back(out.base_pose_world.translation());
  };
  for (int k = 0; k < 20; ++k) tick(StancePhase::LeftSupport, weight_N, 0.0);
  EXPECT_FALSE(out[Side::Right].contact);
  expectPose(out.base_pose_world, scene.base_pose_world, kTol, "left support");
  bool touched_down = false, lifted_off = false;
  for (int k = 0; k <= ramp_ticks; ++k) {
    const double s = static_cast<double>(k) / ramp_ticks;
    tick(StancePhase::DoubleSupport, weight_N * (1.0 - s), weight_N * s);
    touched_down = touched_down || out[Side::Right].contact;
    lifted_off = lifted_off || (touched_down && !out[Side::Left].contact);
  }
  EXPECT_TRUE(touched_down);
  EXPECT_TRUE(lifted_off);
  for (int k = 0; k < 20; ++k) tick(StancePhase::RightSupport, 0.0, weight_N);

  // End: the right foot alone, on the ground plane: the base is `gap` above the truth.
  const Eigen::Vector3d expected_end = scene.base_pose_world.translation() + Eigen::Vector3d(0, 0, gap);
  EXPECT_LT((base.back() - expected_end).norm(), kTol);
  // Smooth: no tick moves the base by more than the weight transfer explains (at most
  // ~0.7 % of the weight per tick here); a switch without blending would jump by `gap`.
  double max_step = 0.0;
  for (size_t k = 1; k < base.size(); ++k) max_step = std::max(max_step, (base[k] - base[k - 1]).norm());
  EXPECT_LT(max_step, 0.01 * std::abs(gap)) << "gap " << gap;
  // Horizontal position and heading never move (the anchors agree on them).
  for (const Eigen::Vector3d& p : base)
    EXPECT_LT((p - scene.base_pose_world.translation()).head<2>().norm(), kTol);
}

TEST(Estimator, InitRejectsBadInputs) {
  Hrp4 hrp4;
  Scene scene(hrp4, farBase(), hrp4.posture());
  const Eigen::Isometry3d L = scene.solePose(Side::Left);
  const Eigen::Isometry3d R = scene.solePose(Side::Right);
  const auto message = [&](const RobotDescription& robot, const EstimatorConfig& config,
                           const Eigen::Isometry3d& left) -> std::string {
    Estimator est;
    try {
      est.init(hrp4.model, robot, config, left, R);
    } catch (const std::invalid_argument& e) {
      EXPECT_FALSE(est.initialized());
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(hrp4.robot, {}, L), "");
  {
    EstimatorConfig c;
    c.contact_on_force_N = 20.0;
    c.contact_off_force_N = 20.0;
    EXPECT_NE(message(hrp4.robot, c, L).find("contact_on_force_N"), std::string::npos);
  }
  {
    EstimatorConfig c;
    c.control_period_s = 0.0;
    EXPECT_NE(message(hrp4.robot, c, L).find("control_period_s"), std::string::npos);
  }
  {
    RobotDescription robot = hrp4.robot;
    robot.sole_frames.right = "r_toe";
    EXPECT_NE(message(robot, {}, L).find("\"r_toe\""), std::string::npos);
  }
  {
    RobotDescription robot = hrp4.robot;
    robot.imu_frame = "torso";  // behind the chest joints
    EXPECT_NE(message(robot, {}, L).find("fixed to the base"), std::string::npos);
  }
  {
    Eigen::Isometry3d bad = L;
    bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NE(message(hrp4.robot, {}, bad).find("initial_left_sole_world"), std::string::npos);
    bad = L;
    bad.linear() *= 1.1;
    EXPECT_NE(message(hrp4.robot, {}, bad).find("orthonormal"), std::string::npos);
  }
}

}  // namespace
}  // namespace softwalk
