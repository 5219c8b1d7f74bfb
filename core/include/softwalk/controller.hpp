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
//
// Configuration and model: config() is the ControllerConfig exactly as the user wrote it.
// What init() derives from the robot (COM height, mass, sole size, the "-omega" pole, the
// control period handed to every component) lives in the ControllerModel, model(), with
// the effective per-component configurations built from both.
#pragma once

#include "softwalk/estimator.hpp"
#include "softwalk/footstep_plan.hpp"
#include "softwalk/hal/types.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/robot_description.hpp"
#include "softwalk/stabilizer.hpp"
#include "softwalk/step_adjustment.hpp"
#include "softwalk/support_area.hpp"
#include "softwalk/walking_pattern.hpp"
#include "softwalk/whole_body_ik.hpp"
#include "softwalk/zmp_lag_estimator.hpp"

#include <complex>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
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
  /// The factor the scenario's sizes were scaled by (walk.sizes_for_robot: this robot's
  /// half-sitting COM height over the named robot's), 1 if they are this robot's.
  double size_scale = 1.0;
};

/// A ZMP-COM pole written as "-omega" in a configuration: the controller replaces it by
/// -sqrt(g / z_c) once it knows the robot's COM height (paper VI uses (-4, -4, -3, -omega)).
inline const std::complex<double> kOmegaPole{std::numeric_limits<double>::quiet_NaN(), 0.0};

struct ControllerConfig {
  double control_period_s = 0.005;
  /// Time to move from the start posture to half-sitting [s]; 0 jumps (only sensible
  /// when the robot already is in half-sitting).
  double posture_transition_s = 1.0;
  /// Standing starts from the measured COM (WalkingPatternGenerator::resetFrom): the COM
  /// reference where the robot's is, the ZMP reference moving from there to the middle of
  /// the feet over this long (minimum jerk); the walk starts after it. 0: the references
  /// start at rest above the middle of the feet, a jump by the COM's offset [s].
  double start_blend_s = 1.0;
  bool stabilizer_enabled = true;  ///< false: open loop (paper's baseline)
  StabilizerConfig stabilizer;
  WalkingPatternConfig wpg;
  WholeBodyIkConfig ik;
  EstimatorConfig estimator;
  SafetyConfig safety;
  StepAdjustmentConfig step_adjustment;  ///< off by default (step_adjustment.hpp)
  WalkPlan walk;
  /// Identified ZMP lag per axis (softwalk-identify), replacing stabilizer.zmp_com's
  /// zmp_lag_s on that axis when set [s].
  std::optional<double> zmp_lag_x_s;
  std::optional<double> zmp_lag_y_s;
  /// The online lag estimate (both axes; dt_s and initial_lag_s are set by init from the
  /// control period and the gains' T_p).
  ZmpLagEstimatorConfig zmp_lag_estimator;
  /// Online T_p of the ZMP-COM gains from the lag estimate, per axis (off by default).
  ZmpLagAdaptationConfig zmp_lag_adaptation;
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
  /// Support area at the end of the tick: the sole rectangles of the feet this tick's
  /// reference has on the ground (reference.phase) at the tick's estimated sole poses,
  /// world ground plane [m] (support_area.hpp). The safety check of the tick used the
  /// previous tick's reference phase instead: it runs before the WPG's update.
  geometry2d::ConvexPolygon support_world;
  /// Step adjustment: how far the landing of the swing under way was moved from the plan
  /// (world x, y) [m]; zero when none.
  Eigen::Vector2d step_adjustment_world = Eigen::Vector2d::Zero();
  int steps_adjusted = 0;   ///< swings whose landing step adjustment moved, since init
  int early_touchdowns = 0;  ///< swings ended by an early touch-down, since init
  SupportBox support_box_world;  ///< the same rectangles' axis-aligned bounding box
  /// Online estimate of the lag of the measured ZMP behind the realised control ZMP, per
  /// world axis (zmp_lag_estimator.hpp) [s], and whether it is confident.
  Eigen::Vector2d zmp_lag_estimate_s = Eigen::Vector2d::Zero();
  std::array<bool, 2> zmp_lag_confident{false, false};
  /// The T_p the ZMP-COM gains are computed for at the end of the tick, per world axis
  /// (the configured one, or the adapted one with zmp_lag_adaptation) [s], and the gains.
  Eigen::Vector2d zmp_lag_design_s = Eigen::Vector2d::Zero();
  std::array<ZmpComGains, 2> zmp_com_gains{};
};

// The telemetry is copied into fixed-size snapshots inside the tick: no member may own memory.
static_assert(std::is_trivially_destructible_v<ControllerTelemetry>,
              "ControllerTelemetry must hold no heap-owning member");

/// What Controller::init() derives from the kinematic model, the robot description and
/// the configuration, fixed afterwards. World frame: the nominal stance's (feet midpoint
/// at the origin, soles on z = 0, x forward).
struct ControllerModel {
  double control_period_s = 0.005;  ///< tick period of every component [s] (the config's)
  /// z_c of the LIPM: the half-sitting COM height above the soles' mean height [m].
  double com_height_m = 0.0;
  double gravity_mps2 = 9.81;   ///< the stabilizer's g (distribution.gravity_mps2) [m/s^2]
  /// LIPM natural frequency sqrt(g / z_c) [1/s]; "-omega" poles become -omega_rad_s.
  double omega_rad_s = 0.0;
  double total_mass_kg = 0.0;   ///< M of eq. (11), the kinematic model's mass [kg]
  /// Each foot's share of the weight in double support, 0.5 M g [N] (paper VI): the
  /// admittance's nominal vertical force.
  double nominal_force_z_N = 0.0;
  SoleGeometry sole;            ///< contact rectangle of each sole (half sizes) [m]
  /// Half-sitting in the model's joint order [rad]: the posture ramp's goal and the
  /// whole-body kinematics' posture target.
  Eigen::VectorXd half_sitting;
  /// The nominal stance: half-sitting soles, the estimator's initial anchors and the
  /// frame the walk plan is written in.
  InitialStance nominal_stance;
  std::array<Eigen::Isometry3d, 2> nominal_sole_world{Eigen::Isometry3d::Identity(),
                                                      Eigen::Isometry3d::Identity()};
  /// Base pose of the nominal stance: the whole-body kinematics' first base estimate.
  Eigen::Isometry3d nominal_base_world = Eigen::Isometry3d::Identity();
  /// The torso's half-sitting attitude above an upright pelvis (HRP-4 leans its chest
  /// forward): the whole-body kinematics keeps it.
  Eigen::Matrix3d torso_in_upright = Eigen::Matrix3d::Identity();

  // Effective configurations handed to the components: the user's, with the derived
  // values above filled in.
  EstimatorConfig estimator;
  WalkingPatternConfig wpg;
  StabilizerConfig stabilizer;
  WholeBodyIkConfig ik;
};

class Controller {
 public:
  /// Throws std::invalid_argument naming what is wrong (joints or frames the model
  /// lacks, invalid gains, a footstep plan that collides, ...).
  void init(const KinematicModel& model, const RobotDescription& robot,
            const ControllerConfig& config);

  /// One tick. `command` must be sized to the model's joints (JointCommand::resize); a
  /// command of another size is not resized (that would allocate): its position is left
  /// as it is and its mode set to the damped hold.
  void update(const hal::RobotState& state, hal::JointCommand& command) noexcept;

  /// Asks the controller to stop: it keeps holding its last posture target.
  void stop();

  ControllerState state() const { return state_; }
  int64_t tick() const { return tick_; }
  const ControllerTelemetry& telemetry() const { return telemetry_; }
  const EstimatorOutput& estimate() const { return estimator_.output(); }
  /// Half-sitting in the model's joint order [rad].
  const Eigen::VectorXd& halfSitting() const { return model_.half_sitting; }
  /// The configuration exactly as given to init().
  const ControllerConfig& config() const { return config_; }
  /// What init() derived from the robot and the configuration.
  const ControllerModel& model() const { return model_; }
  /// The whole-body kinematics (e.g. whether its closed-form legs apply, and why not).
  const WholeBodyIk& wholeBodyIk() const { return ik_; }
  /// The stabilizer (e.g. the ZMP-COM tracker's poles, COM height and current T_p).
  const Stabilizer& stabilizer() const { return stabilizer_; }
  /// The footsteps of the walk in the initial stance's frame (midpoint at the origin).
  const FootstepPlan& plannedWalk() const { return walk_plan_local_; }

 private:
  void enterStanding() noexcept;
  void startWalking() noexcept;
  /// The Standing and Walking tick: safety check, then the balance pipeline, with the
  /// walk's footstep streaming before and its start or end check after.
  void runBalancing() noexcept;
  void balance() noexcept;
  bool checkSafety() noexcept;

  ControllerConfig config_;
  ControllerModel model_;
  ControllerState state_ = ControllerState::Init;
  SafetyEvent safety_event_ = SafetyEvent::None;
  int64_t tick_ = 0;
  /// The feet and the tick of the support hull the safety check last built (reused for
  /// the telemetry when the reference kept those feet).
  StancePhase support_phase_ = StancePhase::DoubleSupport;
  int64_t support_tick_ = -1;
  double time_s_ = 0.0;
  double phase_time_s_ = 0.0;
  int invalid_ticks_ = 0;
  bool estimator_started_ = false;

  Estimator estimator_;
  WalkingPatternGenerator wpg_;
  Stabilizer stabilizer_;
  WholeBodyIk ik_;
  FootstepPlan walk_plan_local_;
  int next_step_ = 0;         ///< next footstep of the plan to stream into the WPG
  /// Step adjustment of the swing under way: the landing's offset from the plan applied.
  Eigen::Vector2d step_offset_applied_ = Eigen::Vector2d::Zero();
  void adjustStep(const EstimatorOutput& est) noexcept;
  void shiftUnstreamedSteps(const Eigen::Vector2d& delta_xy) noexcept;

  Eigen::VectorXd q_start_;
  Eigen::VectorXd q_target_;
  Eigen::Isometry3d ik_base_world_ = Eigen::Isometry3d::Identity();
  /// Per foot: where it stands (anchor) in contact, its WPG target otherwise.
  std::array<Eigen::Isometry3d, 2> contact_pose_world_{Eigen::Isometry3d::Identity(),
                                                       Eigen::Isometry3d::Identity()};
  StancePhase expected_phase_ = StancePhase::DoubleSupport;
  std::array<ZmpLagEstimator, 2> zmp_lag_{};  ///< world x, y
  ControllerTelemetry telemetry_;
};

/// Half-sitting of `robot` as a joint vector in `model`'s order. Throws
/// std::invalid_argument naming a joint the model lacks or an angle beyond its limits.
Eigen::VectorXd halfSittingPosture(const KinematicModel& model, const RobotDescription& robot);

}  // namespace softwalk
