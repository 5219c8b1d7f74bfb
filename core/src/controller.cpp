#include "softwalk/controller.hpp"

#include "softwalk/geometry2d.hpp"
#include "softwalk/support_area.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace softwalk {

namespace {

Eigen::Isometry3d poseFromFoot(const FootPose& foot) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(foot.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = foot.position_world;
  return X;
}

/// The admittance offset delta = [P, Theta] (sole frame) as a transform in the sole frame.
Eigen::Isometry3d offsetTransform(const SoleOffset6d& delta) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d theta = delta.tail<3>();
  const double angle = theta.norm();
  if (angle > 1e-12) X.linear() = Eigen::AngleAxisd(angle, theta / angle).toRotationMatrix();
  X.translation() = delta.head<3>();
  return X;
}

/// The controller's model: the nominal stance from the half-sitting posture, and the
/// derived constants filled into copies of the user's component configurations.
ControllerModel buildModel(const KinematicModel& model, const RobotDescription& robot,
                           const ControllerConfig& config) {
  ControllerModel m;
  m.control_period_s = config.control_period_s;
  m.half_sitting = halfSittingPosture(model, robot);
  m.sole = robot.sole;

  // The nominal stance: half-sitting with the feet's midpoint at the world origin and the
  // soles on z = 0. The world frame of the controller is this stance's frame.
  KinematicData kin(model);
  forwardKinematics(model, kin, Eigen::Isometry3d::Identity(), m.half_sitting);
  const Eigen::Vector3d left0 = framePose(kin, model.frameIndex(robot.sole_frames.left)).translation();
  const Eigen::Vector3d right0 = framePose(kin, model.frameIndex(robot.sole_frames.right)).translation();
  Eigen::Isometry3d base0 = Eigen::Isometry3d::Identity();
  base0.translation() = -Eigen::Vector3d(0.5 * (left0.x() + right0.x()), 0.5 * (left0.y() + right0.y()),
                                         std::min(left0.z(), right0.z()));
  forwardKinematics(model, kin, base0, m.half_sitting);
  const Eigen::Isometry3d left_sole = framePose(kin, model.frameIndex(robot.sole_frames.left));
  const Eigen::Isometry3d right_sole = framePose(kin, model.frameIndex(robot.sole_frames.right));
  // z_c of the LIPM is the robot's own half-sitting COM height above its soles.
  m.com_height_m = centerOfMass(kin).z() - 0.5 * (left_sole.translation().z() +
                                                  right_sole.translation().z());
  m.nominal_base_world = base0;
  m.nominal_sole_world[static_cast<size_t>(index(Side::Left))] = left_sole;
  m.nominal_sole_world[static_cast<size_t>(index(Side::Right))] = right_sole;
  m.nominal_stance.feet[static_cast<size_t>(index(Side::Left))] = {left_sole.translation(), yawOf(left_sole.linear())};
  m.nominal_stance.feet[static_cast<size_t>(index(Side::Right))] = {right_sole.translation(), yawOf(right_sole.linear())};
  // The torso's half-sitting attitude (HRP-4 leans its chest forward): the whole-body
  // kinematics keeps the torso at that attitude above an upright pelvis.
  m.torso_in_upright = framePose(kin, model.frameIndex(robot.torso_frame)).linear();

  m.gravity_mps2 = config.stabilizer.distribution.gravity_mps2;
  m.omega_rad_s = std::sqrt(m.gravity_mps2 / m.com_height_m);  // LIPM: omega^2 = g / z_c
  m.total_mass_kg = model.totalMass();
  m.nominal_force_z_N = 0.5 * m.total_mass_kg * m.gravity_mps2;  // paper VI

  m.estimator = config.estimator;
  m.estimator.control_period_s = m.control_period_s;
  m.wpg = config.wpg;
  m.wpg.com_height_m = m.com_height_m;
  m.wpg.dt_s = m.control_period_s;
  m.stabilizer = config.stabilizer;
  m.stabilizer.zmp_com.com_height_m = m.com_height_m;
  // Paper VI's poles (-4, -4, -3, -omega): a pole written "-omega" is resolved here.
  for (auto& pole : m.stabilizer.zmp_com.poles) {
    if (std::isnan(pole.real())) pole = {-m.omega_rad_s, 0.0};
  }
  m.stabilizer.zmp_com.dt_s = m.control_period_s;
  m.stabilizer.admittance.dt_s = m.control_period_s;
  m.stabilizer.mass_kg = m.total_mass_kg;
  m.stabilizer.admittance.nominal_force_z_N = m.nominal_force_z_N;
  m.stabilizer.distribution.sole_half_length_m = m.sole.half_length_m;
  m.stabilizer.distribution.sole_half_width_m = m.sole.half_width_m;
  m.ik = config.ik;
  m.ik.dt_s = m.control_period_s;
  return m;
}

}  // namespace

const char* toString(ControllerState state) {
  switch (state) {
    case ControllerState::Init: return "init";
    case ControllerState::HalfSitting: return "half_sitting";
    case ControllerState::Standing: return "standing";
    case ControllerState::Walking: return "walking";
    case ControllerState::Stopped: return "stopped";
    case ControllerState::Failsafe: return "failsafe";
  }
  return "unknown";
}

const char* toString(SafetyEvent event) {
  switch (event) {
    case SafetyEvent::None: return "none";
    case SafetyEvent::Tilt: return "tilt";
    case SafetyEvent::ComOutsideSupport: return "com_outside_support";
    case SafetyEvent::InvalidState: return "invalid_state";
  }
  return "unknown";
}

Eigen::VectorXd halfSittingPosture(const KinematicModel& model, const RobotDescription& robot) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.numJoints());
  for (const auto& [name, angle] : robot.half_sitting) {
    const int j = model.jointIndex(name);
    if (j < 0) {
      throw std::invalid_argument("half_sitting_deg: joint '" + name + "' is not in the URDF " +
                                  robot.urdf_path);
    }
    if (angle < model.jointLower()(j) || angle > model.jointUpper()(j)) {
      throw std::invalid_argument("half_sitting_deg: joint '" + name + "' angle " +
                                  std::to_string(angle) + " rad is outside its limits [" +
                                  std::to_string(model.jointLower()(j)) + ", " +
                                  std::to_string(model.jointUpper()(j)) + "]");
    }
    q(j) = angle;
  }
  return q;
}

void Controller::init(const KinematicModel& model, const RobotDescription& robot,
                      const ControllerConfig& config) {
  if (!(config.control_period_s > 0.0)) {
    throw std::invalid_argument("controller: control_period_s must be positive");
  }
  if (!(config.start_blend_s >= 0.0) || !std::isfinite(config.start_blend_s))
    throw std::invalid_argument("controller: start_blend_s must be finite and >= 0");
  validateStepAdjustmentConfig(config.step_adjustment);
  for (const auto& leg : robot.leg_joints) {
    for (const auto& name : leg) {
      if (model.jointIndex(name) < 0) {
        throw std::invalid_argument("leg joint '" + name + "' is not in the URDF " + robot.urdf_path);
      }
    }
  }
  for (const std::string* frame : {&robot.sole_frames.left, &robot.sole_frames.right,
                                   &robot.ft_sensor_frames.left, &robot.ft_sensor_frames.right,
                                   &robot.imu_frame, &robot.torso_frame}) {
    if (model.frameIndex(*frame) < 0) {
      throw std::invalid_argument("frame '" + *frame + "' is not in the URDF " + robot.urdf_path);
    }
  }
  model_ = buildModel(model, robot, config);
  config_ = config;
  q_start_ = model_.half_sitting;
  q_target_ = model_.half_sitting;
  ik_base_world_ = model_.nominal_base_world;
  const InitialStance& stance = model_.nominal_stance;

  estimator_.init(model, robot, model_.estimator,
                  model_.nominal_sole_world[static_cast<size_t>(index(Side::Left))],
                  model_.nominal_sole_world[static_cast<size_t>(index(Side::Right))]);
  wpg_.init(model_.wpg, stance, 0.0);
  stabilizer_.init(model_.stabilizer);
  if (config_.zmp_lag_x_s && stabilizer_.zmpCom().setZmpLag(ZmpComTracker::kAxisX, *config_.zmp_lag_x_s) != ZmpComStatus::Ok) {
    throw std::invalid_argument("identified zmp_lag.x_s is not a valid ZMP lag");
  }
  if (config_.zmp_lag_y_s && stabilizer_.zmpCom().setZmpLag(ZmpComTracker::kAxisY, *config_.zmp_lag_y_s) != ZmpComStatus::Ok) {
    throw std::invalid_argument("identified zmp_lag.y_s is not a valid ZMP lag");
  }
  ik_.init(model, robot, model_.ik);
  if (!config_.zmp_lag_adaptation.valid())
    throw std::invalid_argument(
        "zmp_lag_adaptation: design_ratio_x, design_ratio_y, min_s, max_s and max_log_rate_per_s must be "
        "finite and > 0, min_s <= max_s");
  for (int axis = 0; axis < 2; ++axis) {
    ZmpLagEstimatorConfig lag = config_.zmp_lag_estimator;
    lag.dt_s = model_.control_period_s;
    lag.initial_lag_s = std::clamp(stabilizer_.zmpCom().zmpLag(axis), lag.min_lag_s, lag.max_lag_s);
    if (!zmp_lag_[static_cast<size_t>(axis)].configure(lag))
      throw std::invalid_argument("zmp_lag_estimator: a value is out of range (forgetting in (0, 1], "
                                  "excitation and information >= 0, 0 < min_lag_s < max_lag_s) or the "
                                  "control period " + std::to_string(model_.control_period_s) + " s is not usable");
  }

  // The walk, in the nominal stance's frame; streamed into the WPG when walking starts.
  walk_plan_local_ = FootstepPlan{};
  walk_plan_local_.initial = stance;
  if (config_.walk.enabled) {
    walk_plan_local_ =
        config_.walk.footsteps.empty()
            ? makeFootstepPlan(stance, config_.walk.parameters)
            : makeFootstepPlan(stance, config_.walk.footsteps, FootstepFrame::InitialStance,
                               config_.walk.parameters.ssp_duration_s,
                               config_.walk.parameters.dsp_duration_s);
    validateFootstepPlan(walk_plan_local_);
  }

  state_ = ControllerState::Init;
  safety_event_ = SafetyEvent::None;
  tick_ = 0;
  support_tick_ = -1;
  time_s_ = 0.0;
  phase_time_s_ = 0.0;
  invalid_ticks_ = 0;
  next_step_ = 0;
  expected_phase_ = StancePhase::DoubleSupport;
  telemetry_ = ControllerTelemetry{};
  telemetry_.reference = wpg_.last();
}

void Controller::stop() {
  if (state_ != ControllerState::Failsafe) state_ = ControllerState::Stopped;
}

void Controller::enterStanding() noexcept {
  // The WPG starts at rest over the feet where the estimator sees them.
  const EstimatorOutput& est = estimator_.output();
  InitialStance stance;
  for (Side s : kSides) {
    const Eigen::Isometry3d& X = est[s].sole_pose_world;
    stance.feet[static_cast<size_t>(index(s))] = {X.translation(), yawOf(X.linear())};
  }
  const bool from_measured = config_.start_blend_s > 0.0 && est.has_estimate && est.com_pos_world.allFinite();
  if (!from_measured || !wpg_.resetFrom(stance, time_s_, est.com_pos_world.head<2>(), config_.start_blend_s))
    wpg_.reset(stance, time_s_);
  stabilizer_.reset();
  ik_base_world_ = est.base_pose_world;
  state_ = ControllerState::Standing;
  phase_time_s_ = 0.0;
}

void Controller::startWalking() noexcept {
  // Map the walk from the nominal stance's frame onto the stance the WPG stands on now.
  const WalkingReference& ref = wpg_.last();
  const Eigen::Vector3d mid_now =
      0.5 * (ref.feet[0].pose.position_world + ref.feet[1].pose.position_world);
  const Eigen::Vector3d mid_plan = walk_plan_local_.initial.midpointWorld();
  InitialStance now;
  now.feet = {ref.feet[0].pose, ref.feet[1].pose};
  const double yaw_now = now.headingYaw();  // circular mean: safe across +-pi
  const double yaw_plan = walk_plan_local_.initial.headingYaw();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(yaw_now - yaw_plan, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& step : walk_plan_local_.steps) {
    step.touchdown.position_world = mid_now + R * (step.touchdown.position_world - mid_plan);
    step.touchdown.yaw_rad += yaw_now - yaw_plan;
  }
  walk_plan_local_.initial.feet = {ref.feet[0].pose, ref.feet[1].pose};
  next_step_ = 0;
  state_ = ControllerState::Walking;
  phase_time_s_ = 0.0;
}

bool Controller::checkSafety() noexcept {
  const EstimatorOutput& est = estimator_.output();
  if (!est.kinematics_valid) {
    if (++invalid_ticks_ > config_.safety.max_invalid_ticks) {
      safety_event_ = SafetyEvent::InvalidState;
      return false;
    }
  } else {
    invalid_ticks_ = 0;
  }
  const double tilt = tiltDeg(est.base_pose_world.linear());
  telemetry_.tilt_deg = tilt;
  if (tilt > config_.safety.max_tilt_deg) {
    safety_event_ = SafetyEvent::Tilt;
    return false;
  }
  // COM ground projection against the support hull of the feet the WPG has on the ground.
  // The WPG has not been updated yet this tick: these are the previous reference's feet.
  support_phase_ = wpg_.last().phase;
  support_tick_ = tick_;
  // A swing foot the contact detector finds loaded (an early touch-down, the robot caught
  // on it) is support as well: the hull of the feet the robot stands on.
  StancePhase safety_phase = support_phase_;
  for (Side s : kSides)
    if (safety_phase == singleSupport(other(s)) && est[s].contact) safety_phase = StancePhase::DoubleSupport;
  telemetry_.support_world = supportPolygon(safety_phase, est, model_.sole);
  const geometry2d::ConvexPolygon& support = telemetry_.support_world;
  bool inside = false;
  const Eigen::Vector2d com = est.com_pos_world.head<2>();
  const Eigen::Vector2d nearest = geometry2d::nearestPoint(support, com, &inside);
  telemetry_.com_support_distance_m = inside ? -0.0 : (com - nearest).norm();
  if (!inside && telemetry_.com_support_distance_m > config_.safety.com_support_margin_m) {
    safety_event_ = SafetyEvent::ComOutsideSupport;
    return false;
  }
  return true;
}

void Controller::adjustStep(const EstimatorOutput& est) noexcept {
  const StepAdjustmentConfig& cfg = config_.step_adjustment;
  Footstep step;
  FootPose support;
  double remaining = 0.0;
  if (!wpg_.currentSwing(step, support, remaining)) {
    // The adjusted step has landed. With resync_com, after a move of resync_min_shift_m
    // or more the reference walk goes on from where the robot is, not from where the
    // push found it (the stabilizer would pull it back there).
    if (cfg.resync_com && step_offset_applied_.norm() >= cfg.resync_min_shift_m && est.has_estimate)
      wpg_.resyncCom(est.com_pos_world.head<2>(), est.com_vel_world.head<2>());
    step_offset_applied_.setZero();  // between swings: the next one starts from its plan
    telemetry_.step_adjustment_world.setZero();
    return;
  }
  if (!est.has_estimate) return;
  // Early touch-down: the swing foot found the ground in the second part of its swing
  // (after a push the robot tips towards it): the step has landed, the walk goes on now.
  if (cfg.early_touchdown && est[step.side].contact &&
      remaining <= (1.0 - cfg.early_touchdown_min_progress) * step.ssp_duration_s) {
    Eigen::Vector2d change;
    const Eigen::Vector2d found = est[step.side].sole_pose_world.translation().head<2>();
    if (wpg_.touchdownNow(found, &change)) {
      step_offset_applied_ += change;
      telemetry_.step_adjustment_world = step_offset_applied_;
      shiftUnstreamedSteps(change);
      ++telemetry_.early_touchdowns;
    }
    return;
  }
  if (remaining <= cfg.freeze_before_touchdown_s) return;
  // DCM error: the measured COM's against the reference's (the last tick's).
  const WalkingReference& last = wpg_.last();
  const double w = model_.omega_rad_s;
  const Eigen::Vector2d dcm = est.com_pos_world.head<2>() + est.com_vel_world.head<2>() / w;
  const Eigen::Vector2d dcm_ref = last.com_pos_world.head<2>() + last.com_vel_world.head<2>() / w;
  FootPose planned = step.touchdown;
  planned.position_world.head<2>() -= step_offset_applied_;
  const Eigen::Vector2d want =
      stepAdjustment(cfg, dcm, dcm_ref, w, remaining, step.side, support, planned, model_.sole);
  // No move wanted (the DCM back on the sole, or the landing as it is holds it): the
  // landing stays where it was moved to, no step back and forth on the DCM's way in.
  if (want.squaredNorm() == 0.0) return;
  const Eigen::Vector2d change = want - step_offset_applied_;
  if (change.norm() < cfg.min_change_m) return;
  if (!wpg_.shiftCurrentLanding(change, cfg.freeze_before_touchdown_s, cfg.swing_retarget_s)) return;
  if (step_offset_applied_.squaredNorm() == 0.0) ++telemetry_.steps_adjusted;
  step_offset_applied_ = want;
  telemetry_.step_adjustment_world = want;
  shiftUnstreamedSteps(change);
}

void Controller::shiftUnstreamedSteps(const Eigen::Vector2d& delta_xy) noexcept {
  // The steps not streamed into the WPG yet move with the queued ones.
  for (size_t k = static_cast<size_t>(next_step_); k < walk_plan_local_.steps.size(); ++k)
    walk_plan_local_.steps[k].touchdown.position_world.head<2>() += delta_xy;
}

void Controller::balance() noexcept {
  const EstimatorOutput& est = estimator_.output();
  if (config_.step_adjustment.enabled && state_ == ControllerState::Walking) adjustStep(est);
  const WalkingReference& ref = wpg_.update();
  expected_phase_ = ref.phase;
  telemetry_.reference = ref;

  // Terrain-blind and position-controlled: a foot on the ground is where it landed (the
  // estimator's anchor), not where it was planned. Commanding the plan instead makes the
  // legs fight the contacts and the less loaded foot slides.
  for (Side s : kSides) {
    const auto i = static_cast<size_t>(index(s));
    const FootEstimate& f = est.foot[i];
    contact_pose_world_[i] = (ref.feet[i].in_contact && f.anchor) ? f.anchor_pose_world
                                                                  : poseFromFoot(ref.feet[i].pose);
  }

  StabilizerOutput stab_out;
  telemetry_.stabilizer_active = config_.stabilizer_enabled;
  if (config_.stabilizer_enabled) {
    StabilizerInput in;
    in.phase = ref.phase;
    in.desired.com_pos_world = ref.com_pos_world.head<2>();
    in.desired.com_vel_world = ref.com_vel_world.head<2>();
    in.desired.zmp_pos_world = ref.zmp_world;
    in.measured.com_pos_world = est.com_pos_world.head<2>();
    in.measured.com_vel_world = est.com_vel_world.head<2>();
    in.measured.zmp_pos_world = est.zmp_world.head<2>();
    in.com_pos_world = est.com_pos_world;
    for (Side s : kSides) {
      const auto i = static_cast<size_t>(index(s));
      const Eigen::Isometry3d& contact = contact_pose_world_[i];
      in.feet[i] = {contact.translation().head<2>(), yawOf(contact.linear())};
      const FootEstimate& f = est.foot[i];
      in.cop_valid[i] = f.cop_valid;
      SoleWrench6d& mu = in.mu_measured_sole[i];
      mu.head<3>() = f.force_sole;
      mu(SoleRow::kCopX) = f.cop_sole.x();
      mu(SoleRow::kCopY) = f.cop_sole.y();
      // Torsion about the vertical through the CoP (eq. 13's Gamma_z).
      mu(SoleRow::kTorsionZ) =
          f.moment_sole.z() - (f.cop_sole.x() * f.force_sole.y() - f.cop_sole.y() * f.force_sole.x());
    }
    stabilizer_.update(in, stab_out, telemetry_.stabilizer);
    // The lag of the measured ZMP behind the one the distribution realised, where the
    // measurement means what the plan means: every foot the reference has down measures
    // its CoP and no other foot does (no lift-off or touch-down in progress).
    bool lag_valid = stab_out.ok && est.zmp_valid;
    for (Side s : kSides) {
      const auto i = static_cast<size_t>(index(s));
      lag_valid = lag_valid && ref.feet[i].in_contact == est.foot[i].cop_valid;
    }
    for (int axis = 0; axis < 2; ++axis) {
      ZmpLagEstimator& lag = zmp_lag_[static_cast<size_t>(axis)];
      lag.update(est.zmp_world[axis], telemetry_.stabilizer.zmp_feasible_world[axis], lag_valid);
      telemetry_.zmp_lag_estimate_s[axis] = lag.lag_s();
      telemetry_.zmp_lag_confident[static_cast<size_t>(axis)] = lag.confident();
      // Only while walking: standing, the ZMP moves by noise and the start's blend, a few
      // millimetres that can make the estimate confident at a meaningless value (sagittal
      // 0.005 s, the bound, at the start of brisk_gravel), which the law would follow.
      if (config_.zmp_lag_adaptation.enabled && state_ == ControllerState::Walking) {
        // The gains of the next tick (bumpless: ZmpComTracker keeps k_i v continuous). A
        // refused value (it cannot be: the law's output is finite and positive) keeps the old.
        ZmpComTracker& tracker = stabilizer_.zmpCom();
        const double design = adaptZmpLag(config_.zmp_lag_adaptation, axis, tracker.zmpLag(axis), lag.lag_s(),
                                          lag.confident(), model_.control_period_s);
        if (design != tracker.zmpLag(axis)) tracker.setZmpLag(axis, design);
      }
    }
  }
  for (int axis = 0; axis < 2; ++axis) {
    telemetry_.zmp_lag_design_s[axis] = stabilizer_.zmpCom().zmpLag(axis);
    telemetry_.zmp_com_gains[static_cast<size_t>(axis)] = stabilizer_.zmpCom().gains(axis);
  }

  WholeBodyIkTargets targets;
  for (Side s : kSides) {
    const auto i = static_cast<size_t>(index(s));
    Eigen::Isometry3d X = contact_pose_world_[i];
    if (config_.stabilizer_enabled) X = X * offsetTransform(stab_out.offset_sole[i]);
    targets.sole_pose_world[i] = X;
    targets.in_contact[i] = ref.feet[i].in_contact;
    telemetry_.sole_target_world[i] = X;
  }
  targets.com_pos_world = ref.com_pos_world;
  const Eigen::Matrix3d upright = uprightOrientationBetween(
      targets.sole_pose_world[static_cast<size_t>(index(Side::Left))].linear(),
      targets.sole_pose_world[static_cast<size_t>(index(Side::Right))].linear());
  targets.torso_orientation_world = upright * model_.torso_in_upright;
  targets.pelvis_orientation_world = upright;
  targets.posture = &model_.half_sitting;
  telemetry_.ik = ik_.solve(targets, ik_base_world_, q_target_);
}

void Controller::runBalancing() noexcept {
  phase_time_s_ += model_.control_period_s;
  if (!checkSafety()) {
    state_ = ControllerState::Failsafe;
    return;
  }
  const bool walking = state_ == ControllerState::Walking;
  const int total = static_cast<int>(walk_plan_local_.steps.size());
  if (walking) {
    // Stream the plan into the WPG's queue as room frees up.
    while (next_step_ < total &&
           wpg_.appendFootstep(walk_plan_local_.steps[static_cast<size_t>(next_step_)])) {
      ++next_step_;
    }
  }
  balance();
  if (walking) {
    const WalkingReference& ref = wpg_.last();
    telemetry_.steps_completed = next_step_ - ref.pending_steps;
    if (next_step_ == total && ref.finished) {
      telemetry_.walk_finished = true;
      state_ = ControllerState::Standing;
      phase_time_s_ = 0.0;
    }
  } else if (config_.walk.enabled && next_step_ == 0 && walk_plan_local_.steps.size() > 0 &&
             telemetry_.steps_completed == 0 &&
             phase_time_s_ >= std::max(config_.walk.stand_before_s, config_.start_blend_s)) {
    startWalking();
  }
}

void Controller::update(const hal::RobotState& state, hal::JointCommand& command) noexcept {
  const double dt = model_.control_period_s;
  if (state_ != ControllerState::Init) {
    // The feet do not move on the ground unless walking (or fallen): the gyro heading may be
    // corrected to the anchors' then (EstimatorConfig::gyro_heading_time_constant_s).
    const bool feet_still = state_ == ControllerState::HalfSitting || state_ == ControllerState::Standing ||
                            state_ == ControllerState::Stopped;
    estimator_.update(state, expected_phase_, std::numeric_limits<double>::quiet_NaN(), feet_still);
  }
  switch (state_) {
    case ControllerState::Init:
      // Start the ramp from where the robot is, joint by joint; a joint without a valid
      // reading starts at its half-sitting angle.
      for (Eigen::Index j = 0; j < q_start_.size(); ++j) {
        const bool ok = j < state.joint_valid.size() && state.joint_valid(j) &&
                        std::isfinite(state.joint_position(j));
        q_start_(j) = ok ? state.joint_position(j) : model_.half_sitting(j);
      }
      estimator_.update(state, expected_phase_);
      phase_time_s_ = 0.0;
      state_ = ControllerState::HalfSitting;
      [[fallthrough]];
    case ControllerState::HalfSitting: {
      phase_time_s_ += dt;
      const double T = config_.posture_transition_s;
      const double s = T > 0.0 ? std::clamp(phase_time_s_ / T, 0.0, 1.0) : 1.0;
      // Minimum-jerk blend: zero velocity and acceleration at both ends.
      const double blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
      q_target_ = q_start_ + blend * (model_.half_sitting - q_start_);
      if (s >= 1.0) enterStanding();
      break;
    }
    case ControllerState::Standing:
    case ControllerState::Walking:
      runBalancing();
      break;
    case ControllerState::Stopped:
    case ControllerState::Failsafe:
      break;
  }

  command.stamp_ns = state.stamp_ns;
  command.mode = state_ == ControllerState::Failsafe ? hal::ServoMode::DampedHold
                                                     : hal::ServoMode::Position;
  if (command.position.size() == q_target_.size()) {
    command.position = q_target_;
  } else {
    // Resizing would allocate in the tick: refuse the command instead.
    command.mode = hal::ServoMode::DampedHold;
  }
  command.velocity_ff.setZero();
  command.torque_ff.setZero();
  time_s_ += dt;
  ++tick_;
  telemetry_.tick = tick_;
  telemetry_.state = state_;
  telemetry_.safety_event = safety_event_;
  // The support area the tick ends with: this tick's reference feet at this tick's
  // estimated sole poses (what the log and the simulator's ZMP metric look at).
  // (The safety check's hull when it was built this tick for the same feet.)
  const EstimatorOutput& est = estimator_.output();
  if (support_tick_ != tick_ - 1 || support_phase_ != telemetry_.reference.phase)
    telemetry_.support_world = supportPolygon(telemetry_.reference.phase, est, model_.sole);
  telemetry_.support_box_world = supportBoundingBox(telemetry_.reference.phase, est, model_.sole);
}

}  // namespace softwalk
