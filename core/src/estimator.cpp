// State estimation: see softwalk/estimator.hpp for the model and the choices made.
#include "softwalk/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace softwalk {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Heading of a frame: the angle of its x axis projected on the world's horizontal plane.
/// Turning a frame by a about the world z axis adds exactly a to it.
double heading(const Eigen::Matrix3d& R_world_frame) {
  return std::atan2(R_world_frame(1, 0), R_world_frame(0, 0));
}

double wrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

Eigen::Matrix3d rotationZ(double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  Eigen::Matrix3d R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}

bool isRotation(const Eigen::Matrix3d& R) {
  return R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         R.determinant() > 0.0;
}

bool isFresh(int64_t now_ns, int64_t sample_ns, int64_t max_age_ns) {
  return max_age_ns <= 0 || now_ns - sample_ns <= max_age_ns;
}

int requireFrame(const KinematicModel& model, const std::string& name, const char* role) {
  const int frame = model.frameIndex(name);
  if (frame < 0)
    throw std::invalid_argument(std::string("Estimator: the ") + role + " frame \"" + name +
                                "\" is not a frame of the kinematic model");
  return frame;
}

void requirePose(const Eigen::Isometry3d& pose, const char* what) {
  if (!pose.translation().allFinite() || !isRotation(pose.linear()))
    throw std::invalid_argument(std::string("Estimator: ") + what +
                                " must be finite with an orthonormal rotation");
}

}  // namespace

void Estimator::init(const KinematicModel& model, const RobotDescription& robot,
                     const EstimatorConfig& config, const Eigen::Isometry3d& initial_left_sole_world,
                     const Eigen::Isometry3d& initial_right_sole_world) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(config.control_period_s))
    throw std::invalid_argument("Estimator: control_period_s must be finite and > 0");
  if (!positive(config.gravity_mps2))
    throw std::invalid_argument("Estimator: gravity_mps2 must be finite and > 0");
  if (!std::isfinite(config.contact_off_force_N) || !std::isfinite(config.contact_on_force_N) ||
      config.contact_off_force_N < 0.0 || config.contact_on_force_N <= config.contact_off_force_N)
    throw std::invalid_argument(
        "Estimator: contact thresholds must be finite with 0 <= contact_off_force_N < "
        "contact_on_force_N");
  if (!std::isfinite(config.min_cop_force_N) || config.min_cop_force_N < 0.0 ||
      !std::isfinite(config.min_zmp_force_N) || config.min_zmp_force_N < 0.0)
    throw std::invalid_argument("Estimator: min_cop_force_N and min_zmp_force_N must be finite and >= 0");
  if (!std::isfinite(config.com_velocity_cutoff_hz) || !std::isfinite(config.max_sensor_age_s) ||
      !std::isfinite(config.gyro_heading_time_constant_s))
    throw std::invalid_argument(
        "Estimator: com_velocity_cutoff_hz, max_sensor_age_s and gyro_heading_time_constant_s must be finite");
  requirePose(initial_left_sole_world, "initial_left_sole_world");
  requirePose(initial_right_sole_world, "initial_right_sole_world");

  std::array<FootFrames, 2> frames{};
  for (Side s : kSides) {
    FootFrames& f = frames[static_cast<size_t>(index(s))];
    const std::string side = toString(s);
    f.sole = requireFrame(model, robot.sole_frames[s], (side + " sole").c_str());
    f.sensor = requireFrame(model, robot.ft_sensor_frames[s], (side + " F/T sensor").c_str());
    // The mass the sensor carries (see the header): its subtree, or its parent link's when
    // the sensor is a massless frame fixed on that link.
    f.below_sensor = f.sensor;
    if (model.subtreeMass(f.sensor) <= 0.0 && model.frameJoint(f.sensor) < 0 &&
        model.frameParent(f.sensor) >= 0)
      f.below_sensor = model.frameParent(f.sensor);
  }
  const int imu = requireFrame(model, robot.imu_frame, "IMU");
  Eigen::Isometry3d X_base_imu = Eigen::Isometry3d::Identity();
  for (int f = imu; f > 0; f = model.frameParent(f)) {
    if (model.frameJoint(f) >= 0)
      throw std::invalid_argument("Estimator: the IMU frame \"" + robot.imu_frame +
                                  "\" must be fixed to the base link \"" + model.baseFrameName() +
                                  "\" (an actuated joint lies between them)");
    X_base_imu = model.framePlacement(f) * X_base_imu;
  }

  model_.emplace(model);
  data_.emplace(*model_);
  config_ = config;
  frames_ = frames;
  imu_frame_ = imu;
  R_base_imu_ = X_base_imu.linear();
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    foot_mass_kg_[k] = config.compensate_foot_weight ? model_->subtreeMass(frames_[k].below_sensor) : 0.0;
  }
  filter_alpha_ = config.com_velocity_cutoff_hz > 0.0
                      ? 1.0 - std::exp(-2.0 * kPi * config.com_velocity_cutoff_hz * config.control_period_s)
                      : 1.0;
  max_age_ns_ = config.max_sensor_age_s > 0.0 ? static_cast<int64_t>(config.max_sensor_age_s * 1e9) : 0;
  v_.setZero(model_->nv());

  const std::array<const Eigen::Isometry3d*, 2> initial{{&initial_left_sole_world, &initial_right_sole_world}};
  out_ = EstimatorOutput{};
  out_.ground_height_world =
      0.5 * (initial_left_sole_world.translation().z() + initial_right_sole_world.translation().z());
  for (size_t k = 0; k < 2; ++k) {
    anchor_[k] = true;
    contact_[k] = true;
    anchor_pos_world_[k] = initial[k]->translation();
    anchor_heading_[k] = heading(initial[k]->linear());
    force_sole_[k].setZero();
    moment_sole_[k].setZero();
    X_base_sole_[k].setIdentity();
    FootEstimate& foot = out_.foot[k];
    foot.sole_pose_world = *initial[k];
    foot.anchor_pose_world.linear() = rotationZ(anchor_heading_[k]);
    foot.anchor_pose_world.translation() = anchor_pos_world_[k];
    foot.contact = true;
    foot.anchor = true;
    foot.anchor_weight = 0.5;
  }
  R_world_base_held_.setIdentity();
  have_orientation_ = false;
  last_imu_stamp_ns_ = 0;
  have_imu_stamp_ = false;
  gyro_bias_z_ = 0.0;
  gyro_world_held_.setZero();
  com_prev_world_.setZero();
  have_com_prev_ = false;
  have_filter_ = false;
}

bool Estimator::jointsUsable(const hal::RobotState& state) const {
  const Eigen::Index n = model_->numJoints();
  if (state.joint_position.size() != n || state.joint_velocity.size() != n ||
      state.joint_valid.size() != n)
    return false;
  if (!state.joint_valid.all() || !state.joint_position.allFinite() || !state.joint_velocity.allFinite())
    return false;
  if (max_age_ns_ > 0) {
    if (state.joint_stamp_ns.size() != n) return false;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!isFresh(state.stamp_ns, state.joint_stamp_ns[i], max_age_ns_)) return false;
  }
  return true;
}

bool Estimator::imuUsable(const hal::RobotState& state) const {
  const hal::ImuSample& imu = state.imu;
  if (!imu.valid || !imu.orientation_world_imu.coeffs().allFinite() ||
      !imu.angular_velocity_imu.allFinite())
    return false;
  if (std::abs(imu.orientation_world_imu.norm() - 1.0) > 0.1) return false;
  return isFresh(state.stamp_ns, imu.stamp_ns, max_age_ns_);
}

bool Estimator::ftUsable(const hal::RobotState& state, int foot) const {
  if (state.force_torque.size() < 2) return false;
  const hal::ForceTorqueSample& ft = state.force_torque[static_cast<size_t>(foot)];
  return ft.valid && ft.force_sensor.allFinite() && ft.torque_sensor.allFinite() &&
         isFresh(state.stamp_ns, ft.stamp_ns, max_age_ns_);
}

void Estimator::anchorWeights(const std::array<bool, 2>& set, StancePhase phase,
                              double dsp_left_weight, std::array<double, 2>& weights) const {
  weights = {{0.0, 0.0}};
  if (set[0] != set[1]) {
    weights[set[0] ? 0 : 1] = 1.0;
    return;
  }
  if (!set[0]) return;
  if (config_.anchor_blend == AnchorBlend::Phase && phase == StancePhase::DoubleSupport &&
      std::isfinite(dsp_left_weight)) {
    weights[0] = std::clamp(dsp_left_weight, 0.0, 1.0);
    weights[1] = 1.0 - weights[0];
    return;
  }
  // Weight zero at the on threshold: a foot enters and leaves the blend with no jump.
  std::array<double, 2> r{};
  for (size_t k = 0; k < 2; ++k) r[k] = std::max(0.0, force_sole_[k].z() - config_.contact_on_force_N);
  if (r[0] + r[1] <= 1e-9)
    for (size_t k = 0; k < 2; ++k) r[k] = std::max(0.0, force_sole_[k].z());
  const double sum = r[0] + r[1];
  if (sum <= 1e-9) {
    weights = {{0.5, 0.5}};
    return;
  }
  weights = {{r[0] / sum, r[1] / sum}};
}

void Estimator::solveBase(const std::array<double, 2>& weights, const Eigen::Matrix3d& R0,
                          double yaw, Eigen::Matrix3d& R_world_base, Eigen::Vector3d& p_world_base) const {
  // Yaw: turn the provisional base about the world z axis so that the anchor soles'
  // headings match their anchors (the heading offsets of the two feet are unwrapped
  // against each other before blending), unless the caller gives the turn.
  if (!std::isfinite(yaw)) {
    yaw = 0.0;
    bool first = true;
    double reference = 0.0;
    for (size_t k = 0; k < 2; ++k) {
      if (weights[k] <= 0.0) continue;
      const double offset = wrapAngle(anchor_heading_[k] - heading(R0 * X_base_sole_[k].linear()));
      if (first) {
        reference = offset;
        first = false;
      }
      yaw += weights[k] * (reference + wrapAngle(offset - reference));
    }
  }
  R_world_base = rotationZ(yaw) * R0;
  // Position: each anchor sole origin at its anchor (contacts do not translate, VI-A).
  p_world_base.setZero();
  for (size_t k = 0; k < 2; ++k)
    if (weights[k] > 0.0)
      p_world_base += weights[k] * (anchor_pos_world_[k] - R_world_base * X_base_sole_[k].translation());
}

bool Estimator::update(const hal::RobotState& state, StancePhase expected_phase,
                       double dsp_left_weight, bool feet_still) noexcept {
  if (!data_) return false;
  const KinematicModel& model = *model_;
  KinematicData& data = *data_;
  out_.stamp_ns = state.stamp_ns;

  if (!jointsUsable(state)) {
    // Nothing can be placed without the encoders: hold the whole estimate.
    out_.kinematics_valid = false;
    out_.imu_valid = imuUsable(state);
    out_.zmp_valid = false;
    for (size_t k = 0; k < 2; ++k) {
      out_.foot[k].ft_valid = false;
      out_.foot[k].cop_valid = false;
    }
    return false;
  }

  // 1. Encoders only: every frame in the base frame.
  if (!forwardKinematics(model, data, Eigen::Isometry3d::Identity(), state.joint_position)) {
    out_.kinematics_valid = false;
    return false;
  }
  for (size_t k = 0; k < 2; ++k) X_base_sole_[k] = framePose(data, frames_[k].sole);

  // 2. Provisional base orientation R0: roll and pitch are right, yaw is fixed in step 4.
  const bool imu_ok = imuUsable(state);
  Eigen::Matrix3d R0;
  if (imu_ok) {
    R0 = state.imu.orientation_world_imu.normalized().toRotationMatrix() * R_base_imu_.transpose();
  } else if (have_orientation_) {
    R0 = R_world_base_held_;
  } else {
    // No IMU yet: the first anchor sole lies flat with its anchor's heading.
    const size_t k = anchor_[0] ? 0 : 1;
    R0 = rotationZ(anchor_heading_[k]) * X_base_sole_[k].linear().transpose();
  }

  // Yaw turn of R0 when it does not come from the anchors (NaN: from the anchors).
  double yaw = std::numeric_limits<double>::quiet_NaN();
  double gyro_dt = 0.0;
  if (config_.yaw_source == YawSource::Imu) {
    yaw = 0.0;
  } else if (config_.yaw_source == YawSource::Gyro && have_orientation_) {
    yaw = 0.0;  // no IMU sample: the held orientation's
    if (imu_ok) {
      // Attitude propagated by the gyro (base axes) over the samples' interval; its heading
      // replaces R0's, R0 keeping the IMU's gravity direction.
      gyro_dt = config_.control_period_s;
      if (have_imu_stamp_)
        gyro_dt = std::clamp(1e-9 * static_cast<double>(state.imu.stamp_ns - last_imu_stamp_ns_), 0.0, 0.1);
      const Eigen::Vector3d rotation = R_base_imu_ * state.imu.angular_velocity_imu * gyro_dt;
      const double angle = rotation.norm();
      Eigen::Matrix3d R_pred = R_world_base_held_;
      if (angle > 0.0) R_pred = R_pred * Eigen::AngleAxisd(angle, rotation / angle).toRotationMatrix();
      yaw = wrapAngle(heading(R_pred) - gyro_bias_z_ * gyro_dt - heading(R0));
    }
  }
  if (imu_ok) {
    last_imu_stamp_ns_ = state.imu.stamp_ns;
    have_imu_stamp_ = true;
  }

  // 3. Ground wrenches in sole axes about the sole origins, contact detection.
  const Eigen::Vector3d gravity_base = R0.transpose() * Eigen::Vector3d(0.0, 0.0, -config_.gravity_mps2);
  std::array<bool, 2> ft_ok{};
  for (size_t k = 0; k < 2; ++k) {
    ft_ok[k] = ftUsable(state, static_cast<int>(k));
    if (!ft_ok[k]) continue;
    const hal::ForceTorqueSample& ft = state.force_torque[k];
    const Eigen::Isometry3d& X_base_sole = X_base_sole_[k];
    const Eigen::Isometry3d& X_base_sensor = framePose(data, frames_[k].sensor);
    const Eigen::Matrix3d R_sole_base = X_base_sole.linear().transpose();
    const Eigen::Matrix3d R_sole_sensor = R_sole_base * X_base_sensor.linear();
    const Eigen::Vector3d r_sole_sensor =
        R_sole_base * (X_base_sensor.translation() - X_base_sole.translation());
    Eigen::Vector3d force = R_sole_sensor * ft.force_sensor;
    // Moment transfer to the sole origin: M_sole = M_sensor + r x F, r = p_sensor - p_sole.
    Eigen::Vector3d moment = R_sole_sensor * ft.torque_sensor + r_sole_sensor.cross(force);
    const double mass = foot_mass_kg_[k];
    if (mass > 0.0) {
      // The sensor also holds up the foot: ground = sensor - weight of the foot.
      const int below = frames_[k].below_sensor;
      const Eigen::Vector3d com_base = data.subtree_mass_com_world[static_cast<size_t>(below)] /
                                       model.subtreeMass(below);
      const Eigen::Vector3d weight_sole = mass * (R_sole_base * gravity_base);
      const Eigen::Vector3d r_sole_com = R_sole_base * (com_base - X_base_sole.translation());
      force -= weight_sole;
      moment -= r_sole_com.cross(weight_sole);
    }
    force_sole_[k] = force;
    moment_sole_[k] = moment;
    // Hysteresis on the sole-normal force.
    const double fn = force.z();
    if (contact_[k] && fn < config_.contact_off_force_N) contact_[k] = false;
    else if (!contact_[k] && fn >= config_.contact_on_force_N) contact_[k] = true;
  }

  // 4. Anchors: detector AND WPG; else detector alone; else keep the previous ones.
  std::array<bool, 2> expected{};
  std::array<bool, 2> anchor_now{};
  bool mismatch = false;
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    expected[k] = inContact(expected_phase, s);
    anchor_now[k] = contact_[k] && expected[k];
    mismatch = mismatch || (contact_[k] != expected[k]);
  }
  bool fallback = false;
  if (!anchor_now[0] && !anchor_now[1]) {
    fallback = true;
    anchor_now = contact_;
    if (!anchor_now[0] && !anchor_now[1]) anchor_now = anchor_;
  }
  // Base from the feet that were anchors last tick (they have not moved since); feet that
  // become anchors now are recorded from it; then the base from the current anchors.
  std::array<double, 2> weights{};
  Eigen::Matrix3d R_world_base;
  Eigen::Vector3d p_world_base;
  if (anchor_now != anchor_) {
    anchorWeights(anchor_, expected_phase, dsp_left_weight, weights);
    solveBase(weights, R0, yaw, R_world_base, p_world_base);
    for (size_t k = 0; k < 2; ++k) {
      if (!anchor_now[k] || anchor_[k]) continue;
      const Eigen::Matrix3d R_world_sole = R_world_base * X_base_sole_[k].linear();
      anchor_pos_world_[k] = p_world_base + R_world_base * X_base_sole_[k].translation();
      anchor_pos_world_[k].z() = out_.ground_height_world;  // terrain-blind flat ground
      anchor_heading_[k] = heading(R_world_sole);
    }
  }
  anchorWeights(anchor_now, expected_phase, dsp_left_weight, weights);
  solveBase(weights, R0, yaw, R_world_base, p_world_base);
  const double tau = config_.gyro_heading_time_constant_s;
  const bool observe = gyro_dt > 0.0 && tau > 0.0 && feet_still && anchor_now[0] && anchor_now[1] &&
                       expected_phase == StancePhase::DoubleSupport;
  if (observe) {
    // Feet standing still: the anchors' heading is the reference. Observer
    // psi' = w - b + (2 / tau) nu, b' = -nu / tau^2, nu = psi_anchors - psi (both poles at
    // -1 / tau): the heading error decays and the bias converges to the gyro's.
    Eigen::Matrix3d R_anchors;
    Eigen::Vector3d p_anchors;
    solveBase(weights, R0, std::numeric_limits<double>::quiet_NaN(), R_anchors, p_anchors);
    const double nu = wrapAngle(heading(R_anchors) - heading(R_world_base));
    const double gain = std::min(1.0, 2.0 * gyro_dt / tau);
    gyro_bias_z_ -= nu * gyro_dt / (tau * tau);
    yaw = wrapAngle(yaw + gain * nu);
    solveBase(weights, R0, yaw, R_world_base, p_world_base);
  }
  anchor_ = anchor_now;
  if (config_.yaw_source != YawSource::Anchor && !observe) {
    // The heading does not come from the anchors: an anchor's heading follows its sole, so
    // that a loaded sole that twists on the ground is commanded where it is (Controller:
    // a foot in contact is held at its anchor), not turned back to its touch-down heading
    // against the ground through the body. (While the gyro observer runs, the anchors are
    // its reference and hold.)
    for (size_t k = 0; k < 2; ++k)
      if (anchor_now[k]) anchor_heading_[k] = heading(R_world_base * X_base_sole_[k].linear());
  }

  // 5. The estimated base. The kinematics of step 1 stay in the base frame: only the few
  // world quantities below are mapped, instead of moving every frame.
  Eigen::Isometry3d base_pose_world = Eigen::Isometry3d::Identity();
  base_pose_world.linear() = R_world_base;
  base_pose_world.translation() = p_world_base;
  if (!base_pose_world.matrix().allFinite()) {
    out_.kinematics_valid = false;
    return false;
  }
  R_world_base_held_ = R_world_base;
  have_orientation_ = true;
  std::array<Eigen::Isometry3d, 2> X_world_sole;
  for (size_t k = 0; k < 2; ++k) X_world_sole[k] = base_pose_world * X_base_sole_[k];

  // 6. Velocities: base angular velocity from the gyro, base linear velocity such that the
  // weighted anchor sole origins stand still, then the COM velocity. The kinematic
  // velocities are linear in v and rotate with the frame: computed in base axes (v in base
  // axes, the data at the base origin) and rotated to world.
  const Eigen::Matrix3d R_world_imu = R_world_base * framePose(data, imu_frame_).linear();
  if (imu_ok) gyro_world_held_ = R_world_imu * state.imu.angular_velocity_imu;
  v_.setZero();
  v_.segment<3>(3) = R_world_base.transpose() * gyro_world_held_;
  v_.tail(model.numJoints()) = state.joint_velocity;
  Eigen::Vector3d base_lin_vel_base = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < 2; ++k) {
    if (weights[k] <= 0.0) continue;
    Eigen::Matrix<double, 6, 1> sole_vel;
    frameVelocity(model, data, frames_[k].sole, v_, sole_vel);
    base_lin_vel_base -= weights[k] * sole_vel.head<3>();
  }
  v_.head<3>() = base_lin_vel_base;
  const Eigen::Vector3d base_lin_vel = R_world_base * base_lin_vel_base;
  Eigen::Vector3d com_vel_base = Eigen::Vector3d::Zero();
  comVelocity(model, data, v_, com_vel_base);
  const Eigen::Vector3d com_vel_kinematic = R_world_base * com_vel_base;
  const Eigen::Vector3d com_world = base_pose_world * centerOfMass(data);
  Eigen::Vector3d com_vel_raw = com_vel_kinematic;
  if (config_.com_velocity_source == ComVelocitySource::FiniteDifference && have_com_prev_)
    com_vel_raw = (com_world - com_prev_world_) / config_.control_period_s;
  com_prev_world_ = com_world;
  have_com_prev_ = true;
  if (!have_filter_) {
    out_.com_vel_world = com_vel_raw;
    have_filter_ = true;
  } else {
    out_.com_vel_world += filter_alpha_ * (com_vel_raw - out_.com_vel_world);
  }

  out_.base_pose_world = base_pose_world;
  out_.base_lin_vel_world = base_lin_vel;
  out_.base_ang_vel_world = gyro_world_held_;
  out_.com_pos_world = com_world;
  out_.com_vel_raw_world = com_vel_raw;
  out_.has_estimate = true;
  out_.kinematics_valid = true;
  out_.imu_valid = imu_ok;
  out_.contact_mismatch = mismatch;
  out_.anchor_fallback = fallback;
  out_.gyro_bias_z_radps = gyro_bias_z_;

  // 7. Per-foot outputs in world, and the net ZMP about a local point.
  Eigen::Vector3d p_ref = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < 2; ++k) p_ref += 0.5 * X_world_sole[k].translation();
  p_ref.z() = out_.ground_height_world;
  Eigen::Vector3d net_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d net_moment_ref = Eigen::Vector3d::Zero();
  bool zmp_computable = true;
  for (size_t k = 0; k < 2; ++k) {
    FootEstimate& foot = out_.foot[k];
    foot.sole_pose_world = X_world_sole[k];
    const Eigen::Matrix3d& R_world_sole = foot.sole_pose_world.linear();
    const Eigen::Vector3d& p_world_sole = foot.sole_pose_world.translation();
    foot.anchor_pose_world.linear() = rotationZ(anchor_heading_[k]);
    foot.anchor_pose_world.translation() = anchor_pos_world_[k];
    foot.force_sole = force_sole_[k];
    foot.moment_sole = moment_sole_[k];
    foot.force_world = R_world_sole * force_sole_[k];
    foot.normal_force_N = force_sole_[k].z();
    foot.anchor_weight = weights[k];
    foot.ft_valid = ft_ok[k];
    foot.contact = contact_[k];
    foot.expected_contact = expected[k];
    foot.anchor = anchor_now[k];
    // (A zero threshold in the config still never divides by zero.)
    foot.cop_valid = ft_ok[k] && foot.normal_force_N >= config_.min_cop_force_N &&
                     foot.normal_force_N > 1e-9;
    if (foot.cop_valid) {
      foot.cop_sole = Eigen::Vector3d(-moment_sole_[k].y() / foot.normal_force_N,
                                      moment_sole_[k].x() / foot.normal_force_N, 0.0);
      foot.cop_world = foot.sole_pose_world * foot.cop_sole;
    }
    if (!ft_ok[k]) {
      if (contact_[k]) zmp_computable = false;  // a loaded foot we cannot read
      continue;
    }
    net_force += foot.force_world;
    net_moment_ref += R_world_sole * moment_sole_[k] + (p_world_sole - p_ref).cross(foot.force_world);
  }
  out_.net_force_world = net_force;
  out_.zmp_valid =
      zmp_computable && net_force.z() >= config_.min_zmp_force_N && net_force.z() > 1e-9;
  if (out_.zmp_valid) {
    // Zero horizontal moment about the ZMP on the plane z = ground height.
    out_.zmp_world = p_ref + Eigen::Vector3d(-net_moment_ref.y() / net_force.z(),
                                             net_moment_ref.x() / net_force.z(), 0.0);
  }
  return imu_ok && ft_ok[0] && ft_ok[1];
}

}  // namespace softwalk
