// The controller's top level: one fixed-step update per tick, from the HAL's RobotState to
// a JointCommand (paper Fig. 2, DESIGN.md section 1):
//
//   estimator -> walking pattern generator -> stabilizer (ZMP-COM tracking, ZMP-force
//   distribution, sole admittance) -> whole-body kinematics -> safety -> command
//
// State machine:
//   Init -> HalfSitting (move from the measured posture to half-sitting)
//        -> Standing (WPG at rest, stabilizer on)
//        -> Walking (footsteps streamed into the WPG) -> Standing -> Stopped (stop())
//   any state -> Failsafe on fall detection (estimated pelvis tilt beyond a limit, or the
//   COM outside the support region by a margin): the servos go to the damped hold and
//   the controller stays there (latched).
//
// Open loop (the paper's baseline): the stabilizer's three layers are off, the WPG's
// references go straight to the whole-body kinematics.
//
// init() builds everything and may throw; update() is real-time (no allocation, no
// exceptions, no I/O).
#pragma once

#include "softwalk/estimator.hpp"
#include "softwalk/footstep_plan.hpp"
#include "softwalk/hal/types.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/robot_description.hpp"
#include "softwalk/stabilizer.hpp"
#include "softwalk/walking_pattern.hpp"
#include "softwalk/whole_body_ik.hpp"

#include <complex>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

namespace softwalk {

enum class ControllerState : uint8_t { Init, HalfSitting, Standing, Walking, Stopped, Failsafe };
const char* toString(ControllerState state);

/// Why the failsafe tripped.
enum class SafetyEvent : uint8_t { None = 0, Tilt = 1, ComOutsideSupport = 2, InvalidState = 3 };
const char* toString(SafetyEvent event);

struct SafetyConfig {
  double max_tilt_deg = 25.0;           ///< estimated pelvis tilt from vertical
  double com_support_margin_m = 0.08;   ///< COM ground projection beyond the support hull
  /// Ticks in a row the estimated state may be unusable before the failsafe trips.
  int max_invalid_ticks = 20;
};

/// The walk: parameters or an explicit footstep list, in the initial stance's frame
/// (x forward from the middle of the feet). Empty: stand only.
struct WalkPlan {
  bool enabled = false;
  FootstepPlanParameters parameters;
  std::vector<FootstepSpec> footsteps;  ///< non-empty: used instead of `parameters`
  double stand_before_s = 1.0;          ///< standing time before the first step
};

/// A ZMP-COM pole written as "-omega" in a configuration: the controller replaces it by
/// -sqrt(g / z_c) once it knows the robot's COM height (paper VI uses (-4, -4, -3, -omega)).
inline const std::complex<double> kOmegaPole{std::numeric_limits<double>::quiet_NaN(), 0.0};

struct ControllerConfig {
  double control_period_s = 0.005;
  /// Time to move from the start posture to half-sitting [s]; 0 jumps (only sensible
  /// when the robot already is in half-sitting).
  double posture_transition_s = 1.0;
  bool stabilizer_enabled = true;  ///< false: open loop (paper's baseline)
  StabilizerConfig stabilizer;
  WalkingPatternConfig wpg;
  WholeBodyIkConfig ik;
  EstimatorConfig estimator;
  SafetyConfig safety;
  WalkPlan walk;
  /// Identified ZMP lag per axis (softwalk-identify), replacing stabilizer.zmp_com's
  /// zmp_lag_s on that axis when set [s].
  std::optional<double> zmp_lag_x_s;
  std::optional<double> zmp_lag_y_s;
};

/// One tick of everything the controller computed, for telemetry and the harness.
struct ControllerTelemetry {
  int64_t tick = 0;
  ControllerState state = ControllerState::Init;
  SafetyEvent safety_event = SafetyEvent::None;
  WalkingReference reference;  ///< what the WPG asked this tick
  StabilizerTelemetry stabilizer;
  bool stabilizer_active = false;
  WholeBodyIkResult ik;
  /// Sole targets sent to the whole-body kinematics (reference + admittance offsets).
  std::array<Eigen::Isometry3d, 2> sole_target_world{Eigen::Isometry3d::Identity(),
                                                     Eigen::Isometry3d::Identity()};
  int steps_completed = 0;   ///< footsteps that have landed
  bool walk_finished = false;
  double tilt_deg = 0.0;     ///< estimated pelvis tilt
  double com_support_distance_m = 0.0;  ///< > 0: COM projection outside the support hull
};

class Controller {
 public:
  /// Throws std::invalid_argument naming what is wrong (joints or frames the model
  /// lacks, invalid gains, a footstep plan that collides, ...).
  void init(const KinematicModel& model, const RobotDescription& robot,
            const ControllerConfig& config);

  /// One tick.
  void update(const hal::RobotState& state, hal::JointCommand& command);

  /// Asks the controller to stop: it keeps holding its last posture target.
  void stop();

  ControllerState state() const { return state_; }
  int64_t tick() const { return tick_; }
  const ControllerTelemetry& telemetry() const { return telemetry_; }
  const EstimatorOutput& estimate() const { return estimator_.output(); }
  /// Half-sitting in the model's joint order [rad].
  const Eigen::VectorXd& halfSitting() const { return q_half_sitting_; }
  const ControllerConfig& config() const { return config_; }
  /// The footsteps of the walk in the initial stance's frame (midpoint at the origin).
  const FootstepPlan& plannedWalk() const { return walk_plan_local_; }

 private:
  void enterStanding();
  void startWalking();
  void balance();
  bool checkSafety();

  const KinematicModel* model_ = nullptr;
  ControllerConfig config_;
  RobotDescription robot_;
  ControllerState state_ = ControllerState::Init;
  SafetyEvent safety_event_ = SafetyEvent::None;
  int64_t tick_ = 0;
  double time_s_ = 0.0;
  double phase_time_s_ = 0.0;
  int invalid_ticks_ = 0;
  bool estimator_started_ = false;

  Estimator estimator_;
  WalkingPatternGenerator wpg_;
  Stabilizer stabilizer_;
  WholeBodyIk ik_;
  std::optional<KinematicData> kin_;  ///< scratch FK for the initial stance
  FootstepPlan walk_plan_local_;
  int next_step_ = 0;         ///< next footstep of the plan to stream into the WPG

  Eigen::VectorXd q_half_sitting_;
  Eigen::VectorXd q_start_;
  Eigen::VectorXd q_target_;
  Eigen::Isometry3d ik_base_world_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d torso_in_upright_ = Eigen::Matrix3d::Identity();  ///< half-sitting torso
  /// Per foot: where it stands (anchor) in contact, its WPG target otherwise.
  std::array<Eigen::Isometry3d, 2> contact_pose_world_{Eigen::Isometry3d::Identity(),
                                                       Eigen::Isometry3d::Identity()};
  StancePhase expected_phase_ = StancePhase::DoubleSupport;
  ControllerTelemetry telemetry_;
};

/// Half-sitting of `robot` as a joint vector in `model`'s order. Throws
/// std::invalid_argument naming a joint the model lacks or an angle beyond its limits.
Eigen::VectorXd halfSittingPosture(const KinematicModel& model, const RobotDescription& robot);

}  // namespace softwalk
