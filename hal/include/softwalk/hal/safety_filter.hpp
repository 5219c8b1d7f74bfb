// Safety filter: a RobotHal that wraps another RobotHal (any backend, the simulator
// included) and checks every state it reads and every command it writes. See
// docs/safety.md for the checks, the tiers and how to clear a fault.
//
//   controller --desired--> SafetyFilter --safe command--> backend --applied--> servos
//
// Checks (each one trips only when strictly beyond its limit):
//   read()   finite values (joints, F/T, IMU), measured position / velocity / effort limits,
//            tracking error |q_meas - q_cmd| for N ticks, joints invalid or not refreshed
//            (stale, then servo fault), state stamps not advancing (stale) or jumping by
//            more than k control periods (loop timing), the backend's per-joint status
//            (link errors, bus-off, a servo's own safe state: level 1; a servo fault or
//            an unrequested power-off: level 3).
//   write()  finite values and a known mode, commanded position within the limits (minus a
//            margin), commanded velocity (change per tick and feed-forward), commanded
//            acceleration (second difference), feed-forward torque.
//
// Tiered safe states, latched (only clearFault() lowers the level):
//   1 DampedHold         any check above: hold the last safe position, low stiffness.
//   2 ZeroTorqueDamping  the hold cannot be held (tracking error in hold for N ticks) or a
//                        state fault persists in level 1 for escalate_ticks.
//   3 Off                servo faults only (a servo reporting a fault or power loss, or a
//                        joint invalid for servo_fault_ticks).
// A biped with servos off falls, so Off is kept for faults where powering the servo is
// worse than falling (hrpsys practice).
//
// read() and write() allocate nothing, throw nothing and take no lock; everything is sized
// at init(). The constructor validates the limits and throws std::invalid_argument.
#pragma once

#include "softwalk/hal/robot_hal.hpp"
#include "softwalk/hal/types.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace softwalk::hal {

/// Safe-state tier. Ordered: a higher level is safer for the hardware, worse for balance.
enum class SafeLevel : uint8_t {
  Normal = 0,             ///< commands pass through unchanged
  DampedHold = 1,         ///< level 1
  ZeroTorqueDamping = 2,  ///< level 2
  ServoOff = 3,           ///< level 3
};

/// Name for telemetry and the run summary ("normal", "damped_hold", "zero_torque_damping",
/// "servo_off").
const char* toString(SafeLevel level);

/// What tripped. Values are stable (they go into logs); add new kinds before kCount.
enum class SafetyEventKind : uint8_t {
  None = 0,
  // Command checks (write()).
  NonFiniteCommand = 1,       ///< NaN or inf in position, velocity_ff or torque_ff
  InvalidCommandMode = 2,     ///< mode is not a ServoMode value
  PositionLimitCommand = 3,   ///< q_cmd outside [lower + margin, upper - margin]
  VelocityLimitCommand = 4,   ///< |q_cmd - q_cmd_prev| / period or |velocity_ff| > limit
  AccelerationLimitCommand = 5,  ///< |q_cmd - 2 q_cmd_prev + q_cmd_prev2| / period^2 > limit
  EffortLimitCommand = 6,     ///< |torque_ff| > effort limit
  // State checks (read()).
  NonFiniteState = 7,         ///< NaN or inf in a valid joint, a valid F/T sample or the IMU
  PositionLimitMeasured = 8,  ///< q_meas outside [lower - tolerance, upper + tolerance]
  VelocityLimitMeasured = 9,  ///< |dq_meas| > scale * velocity limit
  EffortLimitMeasured = 10,   ///< |tau_meas| > scale * effort limit
  TrackingError = 11,         ///< |q_meas - q_cmd| > limit for N ticks in a row
  JointStale = 12,            ///< a joint invalid or not refreshed for joint_stale_ticks
  ServoFault = 13,            ///< a joint invalid for servo_fault_ticks (level 3)
  StateStale = 14,            ///< the state stamp did not advance for state_stale_ticks
  LoopTiming = 15,            ///< the state stamp advanced by more than k periods
  BackendReadError = 16,      ///< the backend's read() returned Error
  BackendWriteError = 17,     ///< the backend's write() returned Error
  // Escalations.
  HoldLost = 18,        ///< tracking error in DampedHold beyond the hold limit for N ticks
  FaultPersisted = 19,  ///< a state fault still present escalate_ticks after level 1
  Requested = 20,       ///< requestSafeState() (operator, runner, signal handler)
  // Backend statuses (RobotState::joint_status).
  LinkErrors = 21,      ///< a joint's frames corrupted, duplicated or late beyond tolerance
  BusOff = 22,          ///< a joint's bus went bus-off
  ServoSafeState = 23,  ///< a servo latched a safe state of its own (watchdog timeout, e-stop)
  kCount = 24,
};
constexpr std::size_t kNumSafetyEventKinds = static_cast<std::size_t>(SafetyEventKind::kCount);

/// snake_case name of an event kind ("tracking_error", ...).
const char* toString(SafetyEventKind kind);

/// One safety event with its cause. Trivially copyable, fixed size.
struct SafetyEventRecord {
  SafetyEventKind kind = SafetyEventKind::None;
  SafeLevel level = SafeLevel::Normal;  ///< the level this event asked for
  int joint = -1;                       ///< controller joint index, -1 if not a joint's
  double value = 0.0;                   ///< the offending value (SI units, or ticks)
  double limit = 0.0;                   ///< the limit it broke
  int64_t stamp_ns = 0;                 ///< stamp of the last state read
  int64_t tick = 0;                     ///< read() count since activate()
};

/// Telemetry snapshot. An "event" is a check becoming active: a condition that stays
/// active over many ticks counts once.
struct SafetyStatus {
  SafeLevel level = SafeLevel::Normal;
  SafetyEventRecord first_event;  ///< first event since init() or the last clearFault()
  SafetyEventRecord last_event;   ///< most recent event
  int64_t event_count = 0;        ///< all events since init() (not reset by clearFault())
  std::array<int64_t, kNumSafetyEventKinds> event_counts{};  ///< per SafetyEventKind
  int64_t clear_count = 0;        ///< successful clearFault() calls
  int64_t tick = 0;               ///< read() count since activate()
};

/// Configuration of the filter (margins, tolerances, tick counts). Defaults suit HRP-4
/// at a 5 ms control period; see docs/safety.md.
struct SafetyFilterConfig {
  /// Commanded positions must stay in [lower + margin, upper - margin] [rad].
  double command_position_margin_rad = 0.0;
  /// Measured positions may exceed the URDF range by this much (servo overshoot) [rad].
  double measured_position_tolerance_rad = 0.05;
  /// Commanded velocity (change per tick) limit as a multiple of the URDF velocity. The
  /// whole-body kinematics already clamps at the URDF velocity; 10% above it is the backstop.
  double command_velocity_scale = 1.1;
  /// Measured velocity limit as a multiple of the URDF velocity.
  double measured_velocity_scale = 1.5;
  /// Commanded joint acceleration limit [rad/s^2], the same for every joint. The walking
  /// controller's commands reach about 1,300 rad/s^2 at the ankles (velocity-clamped IK);
  /// twice that is the default.
  double acceleration_limit_radps2 = 2500.0;
  /// Measured torque and feed-forward limit as a multiple of the URDF effort.
  double effort_scale = 1.0;
  /// Position tracking error |q_meas - q_cmd| [rad] tolerated for fewer than
  /// tracking_error_ticks ticks in a row (Position mode).
  double tracking_error_limit_rad = 0.25;
  int tracking_error_ticks = 20;
  /// The same in DampedHold against the held position: beyond it the hold is lost.
  double hold_tracking_error_limit_rad = 0.5;
  int hold_tracking_error_ticks = 40;
  /// Ticks in level 1 with a state fault still present before level 2.
  int escalate_ticks = 100;
  /// A joint invalid (joint_valid false) or not refreshed (joint_stamp_ns not advancing)
  /// for this many reads in a row is stale (level 1) ...
  int joint_stale_ticks = 3;
  /// ... and invalid for this many reads in a row is a servo fault (level 3).
  int servo_fault_ticks = 40;
  /// false: joint_stamp_ns is not checked (backends that do not stamp joints).
  bool check_joint_stamps = true;
  /// The state stamp not advancing for this many reads in a row: stale state.
  int state_stale_ticks = 3;
  /// The state stamp advancing by more than this many control periods: loop timing fault.
  double max_stamp_gap_periods = 3.0;
  /// clearFault() refuses while any measured joint speed exceeds this [rad/s].
  double clear_max_velocity_radps = 0.2;
};

/// Per-joint limits in the controller's joint order, from the URDF, plus the config.
struct SafetyLimits {
  Eigen::VectorXd position_lower;      ///< [rad], -inf: unlimited
  Eigen::VectorXd position_upper;      ///< [rad], +inf: unlimited
  Eigen::VectorXd velocity;            ///< [rad/s] > 0, +inf: unchecked
  Eigen::VectorXd effort;              ///< [Nm] > 0, +inf: unchecked (torque not reported)
  Eigen::VectorXd acceleration;        ///< [rad/s^2] > 0, +inf: unchecked
  SafetyFilterConfig config;

  /// From URDF limits (KinematicModel::jointLower() etc.); acceleration from the config.
  /// Throws std::invalid_argument (see validate()).
  static SafetyLimits fromJointLimits(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                      const Eigen::VectorXd& velocity,
                                      const Eigen::VectorXd& effort,
                                      const SafetyFilterConfig& config = {});

  int numJoints() const { return static_cast<int>(position_lower.size()); }
  /// Throws std::invalid_argument naming the first problem: sizes differ, NaN, lower >
  /// upper, a non-positive velocity/effort/acceleration limit, a command range emptied
  /// by the margin, a negative tolerance or a tick count below 1.
  void validate() const;
};

/// Outcome of clearFault().
enum class ClearResult : uint8_t {
  Cleared = 0,
  NotFaulted = 1,        ///< the level already is Normal
  NoState = 2,           ///< no state read since the fault: nothing to judge safety by
  FaultActive = 3,       ///< a state check is still failing
  RobotMoving = 4,       ///< a joint moves faster than clear_max_velocity_radps
  NotActive = 5,         ///< clear only while Active (the checks need fresh reads)
};
const char* toString(ClearResult result);

class SafetyFilter final : public RobotHal {
 public:
  /// `backend` must outlive the filter. Throws std::invalid_argument if the limits are
  /// invalid (SafetyLimits::validate()).
  SafetyFilter(RobotHal& backend, SafetyLimits limits);
  SafetyFilter(const SafetyFilter&) = delete;
  SafetyFilter& operator=(const SafetyFilter&) = delete;

  const char* name() const override { return name_.data(); }

  /// Checks the limits against desc (one per joint, positive control period), sizes every
  /// buffer, then forwards to the backend.
  HalStatus init(const HalDescription& desc) override;
  HalStatus configure() override;
  /// Forwards; the next read() gives the reference position (the backend holds the
  /// current position after activate()). Safety level and first event stay latched.
  HalStatus activate() override;
  /// Forwards, then checks the state (only while Active). A backend Error is passed on.
  HalStatus read(RobotState& state) override;
  /// Checks `desired` (in Normal only), sends the safe command, returns in `applied` what
  /// the backend applied. A trip is not an Error: the filter status says what happened.
  /// Returns Error for unsized commands or a write before any read since configure().
  HalStatus write(const JointCommand& desired, JointCommand& applied) override;
  HalStatus deactivate() override;

  LifecycleState lifecycleState() const override { return backend_.lifecycleState(); }
  const Clock& clock() const override { return backend_.clock(); }
  /// The filter's own first error (first trip or misuse), else the backend's.
  const char* lastError() const override;

  // ---- safety --------------------------------------------------------------------------

  const SafetyStatus& status() const { return status_; }
  SafeLevel level() const { return status_.level; }
  bool faulted() const { return status_.level != SafeLevel::Normal; }
  /// The last command asked for and the last one the backend applied (telemetry).
  const JointCommand& desiredCommand() const { return desired_; }
  const JointCommand& appliedCommand() const { return applied_; }
  const SafetyLimits& limits() const { return limits_; }

  /// Lowers the level to Normal if the robot is in a safe state: Active, faulted, the safe
  /// command applied and a state read after it, every state check passing on the last
  /// read (the hold held, in level 1), and every joint slower than
  /// clear_max_velocity_radps. Resets the first event and the command history (the
  /// next command is checked against the measured position). Counters are kept.
  ClearResult clearFault();
  /// Raises the level (never lowers it), e.g. on SIGINT: a Requested event.
  void requestSafeState(SafeLevel level);

 private:
  void beginTick();
  void raise(SafetyEventKind kind, SafeLevel level, int joint, double value, double limit);
  void checkState(const RobotState& state);
  void checkCommand(const JointCommand& desired);
  void buildSafeCommand(const JointCommand& desired);
  void resetHistory(const Eigen::VectorXd& q);
  bool commandSized(const JointCommand& command) const;
  HalStatus misuse(const char* what);

  RobotHal& backend_;
  SafetyLimits limits_;
  std::array<char, 48> name_{};
  HalDescription desc_;
  int n_ = 0;
  double period_s_ = 0.0;
  int64_t period_ns_ = 0;
  bool initialized_ = false;
  ErrorText error_;
  SafetyStatus status_;

  // Event edge detection: bit k set when kind k was active this tick / the previous one.
  uint32_t active_now_ = 0;
  uint32_t active_prev_ = 0;
  bool state_fault_now_ = false;  ///< a state check failed on the last read

  // References, sized at init().
  Eigen::VectorXd q_cmd_prev_;   ///< last safe commanded position
  Eigen::VectorXd q_cmd_prev2_;  ///< the one before
  Eigen::VectorXd q_hold_;       ///< DampedHold target (frozen at the level-1 trip)
  Eigen::VectorXd q_meas_last_;  ///< last finite measured position per joint
  Eigen::VectorXd dq_meas_last_;
  bool have_reference_ = false;   ///< q_cmd_prev_ holds a real position
  bool have_inactive_state_ = false;  ///< q_meas_last_ filled by a read while Inactive
  bool safe_applied_ = false;  ///< the current level's command was sent since it was entered
  int reads_in_safe_ = 0;      ///< reads since then
  ServoMode last_mode_ = ServoMode::Position;

  // Per-joint consecutive-tick counters.
  std::vector<int> tracking_ticks_;
  std::vector<int> hold_tracking_ticks_;
  std::vector<int> joint_stale_ticks_;
  std::vector<int> joint_invalid_ticks_;
  std::vector<int64_t> joint_stamp_last_;
  int state_stale_ticks_ = 0;
  int persist_ticks_ = 0;
  int64_t stamp_last_ = 0;
  bool have_stamp_ = false;

  JointCommand safe_;
  JointCommand desired_;
  JointCommand applied_;
};

}  // namespace softwalk::hal
