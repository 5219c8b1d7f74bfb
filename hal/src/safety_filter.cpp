#include "softwalk/hal/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace softwalk::hal {

namespace {

constexpr uint32_t bit(SafetyEventKind kind) { return 1u << static_cast<unsigned>(kind); }
static_assert(kNumSafetyEventKinds <= 32, "event edge masks are 32-bit");

/// State faults that, still present in level 1, escalate to level 2 after escalate_ticks.
/// Loop timing is a one-off and a tracking error in hold has its own escalation (HoldLost).
constexpr uint32_t kPersistentStateFaults =
    bit(SafetyEventKind::NonFiniteState) | bit(SafetyEventKind::PositionLimitMeasured) |
    bit(SafetyEventKind::VelocityLimitMeasured) | bit(SafetyEventKind::EffortLimitMeasured) |
    bit(SafetyEventKind::JointStale) | bit(SafetyEventKind::StateStale) |
    bit(SafetyEventKind::BackendReadError);

bool validMode(ServoMode mode) { return static_cast<uint8_t>(mode) <= static_cast<uint8_t>(ServoMode::Off); }

ServoMode modeOf(SafeLevel level) {
  switch (level) {
    case SafeLevel::Normal: return ServoMode::Position;
    case SafeLevel::DampedHold: return ServoMode::DampedHold;
    case SafeLevel::ZeroTorqueDamping: return ServoMode::ZeroTorqueDamping;
    case SafeLevel::ServoOff: return ServoMode::Off;
  }
  return ServoMode::Off;
}

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("SafetyLimits: " + what);
}

void checkVector(const Eigen::VectorXd& v, const char* name, Eigen::Index n, bool positive) {
  if (v.size() != n) {
    std::ostringstream os;
    os << name << " has " << v.size() << " entries, position_lower has " << n;
    invalid(os.str());
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::isnan(v[i]) || (positive && !(v[i] > 0.0))) {
      std::ostringstream os;
      os << name << "[" << i << "] = " << v[i] << (positive ? " must be > 0 (+inf: unchecked)" : " is NaN");
      invalid(os.str());
    }
  }
}

void checkPositive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) invalid(std::string(name) + " must be finite and > 0");
}

void checkNonNegative(double value, const char* name) {
  if (!(value >= 0.0) || !std::isfinite(value)) invalid(std::string(name) + " must be finite and >= 0");
}

void checkTicks(int ticks, const char* name) {
  if (ticks < 1) invalid(std::string(name) + " must be >= 1");
}

}  // namespace

const char* toString(SafeLevel level) {
  switch (level) {
    case SafeLevel::Normal: return "normal";
    case SafeLevel::DampedHold: return "damped_hold";
    case SafeLevel::ZeroTorqueDamping: return "zero_torque_damping";
    case SafeLevel::ServoOff: return "servo_off";
  }
  return "unknown";
}

const char* toString(SafetyEventKind kind) {
  switch (kind) {
    case SafetyEventKind::None: return "none";
    case SafetyEventKind::NonFiniteCommand: return "non_finite_command";
    case SafetyEventKind::InvalidCommandMode: return "invalid_command_mode";
    case SafetyEventKind::PositionLimitCommand: return "position_limit_command";
    case SafetyEventKind::VelocityLimitCommand: return "velocity_limit_command";
    case SafetyEventKind::AccelerationLimitCommand: return "acceleration_limit_command";
    case SafetyEventKind::EffortLimitCommand: return "effort_limit_command";
    case SafetyEventKind::NonFiniteState: return "non_finite_state";
    case SafetyEventKind::PositionLimitMeasured: return "position_limit_measured";
    case SafetyEventKind::VelocityLimitMeasured: return "velocity_limit_measured";
    case SafetyEventKind::EffortLimitMeasured: return "effort_limit_measured";
    case SafetyEventKind::TrackingError: return "tracking_error";
    case SafetyEventKind::JointStale: return "joint_stale";
    case SafetyEventKind::ServoFault: return "servo_fault";
    case SafetyEventKind::StateStale: return "state_stale";
    case SafetyEventKind::LoopTiming: return "loop_timing";
    case SafetyEventKind::BackendReadError: return "backend_read_error";
    case SafetyEventKind::BackendWriteError: return "backend_write_error";
    case SafetyEventKind::HoldLost: return "hold_lost";
    case SafetyEventKind::FaultPersisted: return "fault_persisted";
    case SafetyEventKind::Requested: return "requested";
    case SafetyEventKind::LinkErrors: return "link_errors";
    case SafetyEventKind::BusOff: return "bus_off";
    case SafetyEventKind::ServoSafeState: return "servo_safe_state";
    case SafetyEventKind::kCount: break;
  }
  return "unknown";
}

const char* toString(ClearResult result) {
  switch (result) {
    case ClearResult::Cleared: return "cleared";
    case ClearResult::NotFaulted: return "not_faulted";
    case ClearResult::NoState: return "no_state";
    case ClearResult::FaultActive: return "fault_active";
    case ClearResult::RobotMoving: return "robot_moving";
    case ClearResult::NotActive: return "not_active";
  }
  return "unknown";
}

// ---- SafetyLimits ------------------------------------------------------------------------

SafetyLimits SafetyLimits::fromJointLimits(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                           const Eigen::VectorXd& velocity,
                                           const Eigen::VectorXd& effort,
                                           const SafetyFilterConfig& config) {
  SafetyLimits limits;
  limits.position_lower = lower;
  limits.position_upper = upper;
  limits.velocity = velocity;
  limits.effort = effort;
  limits.acceleration = Eigen::VectorXd::Constant(lower.size(), config.acceleration_limit_radps2);
  limits.config = config;
  limits.validate();
  return limits;
}

void SafetyLimits::validate() const {
  const Eigen::Index n = position_lower.size();
  if (n == 0) invalid("no joints");
  checkVector(position_lower, "position_lower", n, false);
  checkVector(position_upper, "position_upper", n, false);
  checkVector(velocity, "velocity", n, true);
  checkVector(effort, "effort", n, true);
  checkVector(acceleration, "acceleration", n, true);
  const SafetyFilterConfig& c = config;
  checkNonNegative(c.command_position_margin_rad, "command_position_margin_rad");
  checkNonNegative(c.measured_position_tolerance_rad, "measured_position_tolerance_rad");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (position_lower[i] + c.command_position_margin_rad >
        position_upper[i] - c.command_position_margin_rad) {
      std::ostringstream os;
      os << "joint " << i << ": range [" << position_lower[i] << ", " << position_upper[i]
         << "] is empty once shrunk by command_position_margin_rad = " << c.command_position_margin_rad;
      invalid(os.str());
    }
  }
  checkPositive(c.command_velocity_scale, "command_velocity_scale");
  checkPositive(c.measured_velocity_scale, "measured_velocity_scale");
  if (!(c.acceleration_limit_radps2 > 0.0)) invalid("acceleration_limit_radps2 must be > 0");
  checkPositive(c.effort_scale, "effort_scale");
  checkPositive(c.tracking_error_limit_rad, "tracking_error_limit_rad");
  checkPositive(c.hold_tracking_error_limit_rad, "hold_tracking_error_limit_rad");
  checkPositive(c.clear_max_velocity_radps, "clear_max_velocity_radps");
  if (!(c.max_stamp_gap_periods >= 1.0) || !std::isfinite(c.max_stamp_gap_periods))
    invalid("max_stamp_gap_periods must be finite and >= 1");
  checkTicks(c.tracking_error_ticks, "tracking_error_ticks");
  checkTicks(c.hold_tracking_error_ticks, "hold_tracking_error_ticks");
  checkTicks(c.escalate_ticks, "escalate_ticks");
  checkTicks(c.joint_stale_ticks, "joint_stale_ticks");
  checkTicks(c.servo_fault_ticks, "servo_fault_ticks");
  checkTicks(c.state_stale_ticks, "state_stale_ticks");
}

// ---- SafetyFilter: lifecycle -------------------------------------------------------------

SafetyFilter::SafetyFilter(RobotHal& backend, SafetyLimits limits)
    : backend_(backend), limits_(std::move(limits)) {
  limits_.validate();
  std::snprintf(name_.data(), name_.size(), "safety(%.32s)", backend_.name());
}

HalStatus SafetyFilter::misuse(const char* what) {
  error_.set("safety filter: %.120s", what);
  return HalStatus::Error;
}

HalStatus SafetyFilter::init(const HalDescription& desc) {
  const int n = static_cast<int>(desc.joint_names.size());
  if (n != limits_.numJoints()) {
    error_.set("safety filter: init: %d joints in the description, %d in the limits", n,
               limits_.numJoints());
    return HalStatus::Error;
  }
  if (!(desc.control_period_s > 0.0) || !std::isfinite(desc.control_period_s))
    return misuse("init: control_period_s must be finite and > 0");
  desc_ = desc;
  n_ = n;
  period_s_ = desc.control_period_s;
  period_ns_ = std::llround(period_s_ * 1e9);

  // Everything read()/write() touches is sized here, once.
  q_cmd_prev_.setZero(n);
  q_cmd_prev2_.setZero(n);
  q_hold_.setZero(n);
  q_meas_last_.setZero(n);
  dq_meas_last_.setZero(n);
  tracking_ticks_.assign(static_cast<size_t>(n), 0);
  hold_tracking_ticks_.assign(static_cast<size_t>(n), 0);
  joint_stale_ticks_.assign(static_cast<size_t>(n), 0);
  joint_invalid_ticks_.assign(static_cast<size_t>(n), 0);
  joint_stamp_last_.assign(static_cast<size_t>(n), std::numeric_limits<int64_t>::min());
  safe_.resize(n);
  desired_.resize(n);
  applied_.resize(n);
  // A finite, in-range reference before any state was read (0 clamped into the range).
  resetHistory(q_meas_last_);
  q_hold_ = q_cmd_prev_;
  initialized_ = true;
  return backend_.init(desc);
}

HalStatus SafetyFilter::configure() {
  if (!initialized_) return misuse("configure: call init() first");
  const HalStatus st = backend_.configure();
  if (st == HalStatus::Ok) {
    error_.clear();
    have_inactive_state_ = false;
  }
  return st;
}

HalStatus SafetyFilter::activate() {
  if (!initialized_) return misuse("activate: call init() first");
  const HalStatus st = backend_.activate();
  if (st != HalStatus::Ok) return st;
  // The backend now holds the current position; the next read() is the reference.
  have_reference_ = false;
  have_stamp_ = false;
  state_stale_ticks_ = 0;
  persist_ticks_ = 0;
  std::fill(tracking_ticks_.begin(), tracking_ticks_.end(), 0);
  std::fill(hold_tracking_ticks_.begin(), hold_tracking_ticks_.end(), 0);
  std::fill(joint_stale_ticks_.begin(), joint_stale_ticks_.end(), 0);
  std::fill(joint_invalid_ticks_.begin(), joint_invalid_ticks_.end(), 0);
  std::fill(joint_stamp_last_.begin(), joint_stamp_last_.end(), std::numeric_limits<int64_t>::min());
  status_.tick = 0;
  active_now_ = active_prev_ = 0;
  state_fault_now_ = false;
  safe_applied_ = false;
  reads_in_safe_ = 0;
  return st;
}

HalStatus SafetyFilter::deactivate() { return backend_.deactivate(); }

const char* SafetyFilter::lastError() const {
  return error_.hasError() ? error_.c_str() : backend_.lastError();
}

// ---- events ------------------------------------------------------------------------------

void SafetyFilter::beginTick() {
  ++status_.tick;
  active_prev_ = active_now_;
  active_now_ = 0;
}

void SafetyFilter::raise(SafetyEventKind kind, SafeLevel level, int joint, double value,
                         double limit) {
  const uint32_t b = bit(kind);
  if ((active_now_ & b) == 0) {
    active_now_ |= b;
    // An event is a check becoming active; a condition held over many ticks counts once.
    if ((active_prev_ & b) == 0) {
      SafetyEventRecord record;
      record.kind = kind;
      record.level = level;
      record.joint = joint;
      record.value = value;
      record.limit = limit;
      record.stamp_ns = stamp_last_;
      record.tick = status_.tick;
      ++status_.event_count;
      ++status_.event_counts[static_cast<size_t>(kind)];
      status_.last_event = record;
      if (status_.first_event.kind == SafetyEventKind::None) {
        status_.first_event = record;
        error_.set("safety: %s joint %d (%.32s) value %.6g limit %.6g -> %s", toString(kind), joint,
                   joint >= 0 ? desc_.joint_names[static_cast<size_t>(joint)].c_str() : "-", value,
                   limit, toString(level));
      }
    }
  }
  if (level > status_.level) {
    // The hold target is frozen at the last command that passed every check.
    if (status_.level == SafeLevel::Normal) q_hold_ = q_cmd_prev_;
    status_.level = level;
    persist_ticks_ = 0;
    safe_applied_ = false;
    reads_in_safe_ = 0;
    std::fill(hold_tracking_ticks_.begin(), hold_tracking_ticks_.end(), 0);
  }
}

void SafetyFilter::requestSafeState(SafeLevel level) {
  if (level == SafeLevel::Normal) return;
  raise(SafetyEventKind::Requested, level, -1, static_cast<double>(level), 0.0);
}

void SafetyFilter::resetHistory(const Eigen::VectorXd& q) {
  const double m = limits_.config.command_position_margin_rad;
  for (int i = 0; i < n_; ++i) {
    const double lo = limits_.position_lower[i] + m;
    const double hi = limits_.position_upper[i] - m;
    const double qi = std::isfinite(q[i]) ? q[i] : 0.0;
    q_cmd_prev_[i] = std::min(std::max(qi, lo), hi);
  }
  q_cmd_prev2_ = q_cmd_prev_;
  last_mode_ = ServoMode::Position;
}

bool SafetyFilter::commandSized(const JointCommand& command) const {
  return command.position.size() == n_ && command.velocity_ff.size() == n_ &&
         command.torque_ff.size() == n_;
}

// ---- read --------------------------------------------------------------------------------

HalStatus SafetyFilter::read(RobotState& state) {
  if (!initialized_) return misuse("read: call init() first");
  const HalStatus st = backend_.read(state);
  const bool sized = state.joint_position.size() == n_ && state.joint_velocity.size() == n_ &&
                     state.joint_torque.size() == n_ && state.joint_stamp_ns.size() == n_ &&
                     state.joint_valid.size() == n_ &&
                     state.joint_status.size() == static_cast<size_t>(n_);
  if (backend_.lifecycleState() != LifecycleState::Active) {
    // Inactive: no checks, but remember where the joints are for a write before any read.
    if (st == HalStatus::Ok && sized) {
      for (int i = 0; i < n_; ++i)
        if (state.joint_valid[i] && std::isfinite(state.joint_position[i]))
          q_meas_last_[i] = state.joint_position[i];
      have_inactive_state_ = true;
    }
    return st;
  }
  if (st == HalStatus::Error) {
    beginTick();
    error_.set("safety filter: backend %.24s read: %.100s", backend_.name(), backend_.lastError());
    raise(SafetyEventKind::BackendReadError, SafeLevel::DampedHold, -1, 0.0, 0.0);
    state_fault_now_ = true;
    return st;
  }
  if (!sized) return misuse("read: RobotState not sized with resize(num_joints, num_ft_sensors)");
  beginTick();
  checkState(state);
  return st;
}

void SafetyFilter::checkState(const RobotState& state) {
  const SafetyFilterConfig& c = limits_.config;

  // Loop timing: the stamp must advance, by at most k periods.
  if (have_stamp_) {
    const int64_t dt_ns = state.stamp_ns - stamp_last_;
    if (dt_ns <= 0) {
      ++state_stale_ticks_;
      if (state_stale_ticks_ >= c.state_stale_ticks)
        raise(SafetyEventKind::StateStale, SafeLevel::DampedHold, -1, state_stale_ticks_,
              c.state_stale_ticks);
    } else {
      state_stale_ticks_ = 0;
      const double gap_periods = static_cast<double>(dt_ns) / static_cast<double>(period_ns_);
      stamp_last_ = state.stamp_ns;
      if (gap_periods > c.max_stamp_gap_periods)
        raise(SafetyEventKind::LoopTiming, SafeLevel::DampedHold, -1, gap_periods,
              c.max_stamp_gap_periods);
    }
  } else {
    stamp_last_ = state.stamp_ns;
    have_stamp_ = true;
  }

  // The first state after activate(): the backend holds this position.
  if (!have_reference_) {
    for (int i = 0; i < n_; ++i)
      if (state.joint_valid[i] && std::isfinite(state.joint_position[i]))
        q_meas_last_[i] = state.joint_position[i];
    resetHistory(q_meas_last_);
    if (status_.level == SafeLevel::Normal) q_hold_ = q_cmd_prev_;
    have_reference_ = true;
  }

  const bool tracking = status_.level == SafeLevel::Normal && last_mode_ == ServoMode::Position;
  const bool holding = status_.level == SafeLevel::DampedHold;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<size_t>(i);
    // Freshness: invalid, or valid but its sample not newer than the last one.
    if (!state.joint_valid[i]) {
      ++joint_invalid_ticks_[k];
      ++joint_stale_ticks_[k];
    } else {
      joint_invalid_ticks_[k] = 0;
      const bool refreshed = !c.check_joint_stamps || state.joint_stamp_ns[i] > joint_stamp_last_[k] ||
                             joint_stamp_last_[k] == std::numeric_limits<int64_t>::min();
      joint_stale_ticks_[k] = refreshed ? 0 : joint_stale_ticks_[k] + 1;
      joint_stamp_last_[k] = std::max(joint_stamp_last_[k], state.joint_stamp_ns[i]);
    }
    // Invalid for long with no better explanation: the servo is presumed dead. When the
    // backend says its link is at fault (link errors, bus-off), the servo is not, and
    // powering it off would only drop the robot.
    const bool link_explains = state.joint_status[k] == JointStatus::LinkErrors ||
                               state.joint_status[k] == JointStatus::BusOff;
    if (joint_invalid_ticks_[k] >= c.servo_fault_ticks && !link_explains)
      raise(SafetyEventKind::ServoFault, SafeLevel::ServoOff, i, joint_invalid_ticks_[k],
            c.servo_fault_ticks);
    if (joint_stale_ticks_[k] >= c.joint_stale_ticks)
      raise(SafetyEventKind::JointStale, SafeLevel::DampedHold, i, joint_stale_ticks_[k],
            c.joint_stale_ticks);
    // The backend's word on the joint. These are latched by the backend or the servo, so
    // they raise an event but do not count as a persisting fault (escalation would only
    // punish the latch); the value is the status code.
    const JointStatus js = state.joint_status[k];
    const double code = static_cast<double>(static_cast<uint8_t>(js));
    switch (js) {
      case JointStatus::Ok:
      case JointStatus::Stale: break;  // judged by joint_valid and the stamps above
      case JointStatus::LinkErrors:
        raise(SafetyEventKind::LinkErrors, SafeLevel::DampedHold, i, code, 0.0);
        break;
      case JointStatus::BusOff:
        raise(SafetyEventKind::BusOff, SafeLevel::DampedHold, i, code, 0.0);
        break;
      case JointStatus::ServoHold:
        raise(SafetyEventKind::ServoSafeState, SafeLevel::DampedHold, i, code, 0.0);
        break;
      case JointStatus::ServoFault:
      case JointStatus::ServoOff:
        raise(SafetyEventKind::ServoFault, SafeLevel::ServoOff, i, code, 0.0);
        break;
    }
    if (!state.joint_valid[i]) continue;  // its values mean nothing

    const double q = state.joint_position[i];
    const double dq = state.joint_velocity[i];
    const double tau = state.joint_torque[i];
    if (!std::isfinite(q) || !std::isfinite(dq) || !std::isfinite(tau)) {
      const double bad = !std::isfinite(q) ? q : (!std::isfinite(dq) ? dq : tau);
      raise(SafetyEventKind::NonFiniteState, SafeLevel::DampedHold, i, bad, 0.0);
      continue;
    }
    q_meas_last_[i] = q;
    dq_meas_last_[i] = dq;

    const double lo = limits_.position_lower[i] - c.measured_position_tolerance_rad;
    const double hi = limits_.position_upper[i] + c.measured_position_tolerance_rad;
    if (q < lo) raise(SafetyEventKind::PositionLimitMeasured, SafeLevel::DampedHold, i, q, lo);
    if (q > hi) raise(SafetyEventKind::PositionLimitMeasured, SafeLevel::DampedHold, i, q, hi);
    const double v_max = c.measured_velocity_scale * limits_.velocity[i];
    if (std::abs(dq) > v_max)
      raise(SafetyEventKind::VelocityLimitMeasured, SafeLevel::DampedHold, i, dq, v_max);
    const double tau_max = c.effort_scale * limits_.effort[i];
    if (std::abs(tau) > tau_max)
      raise(SafetyEventKind::EffortLimitMeasured, SafeLevel::DampedHold, i, tau, tau_max);

    // Tracking against the last command sent (the state follows the previous write).
    if (tracking) {
      const double e = std::abs(q - q_cmd_prev_[i]);
      tracking_ticks_[k] = e > c.tracking_error_limit_rad ? tracking_ticks_[k] + 1 : 0;
      if (tracking_ticks_[k] >= c.tracking_error_ticks)
        raise(SafetyEventKind::TrackingError, SafeLevel::DampedHold, i, e, c.tracking_error_limit_rad);
    } else {
      tracking_ticks_[k] = 0;
    }
    if (holding && safe_applied_) {
      const double e = std::abs(q - q_hold_[i]);
      hold_tracking_ticks_[k] = e > c.hold_tracking_error_limit_rad ? hold_tracking_ticks_[k] + 1 : 0;
      if (hold_tracking_ticks_[k] >= c.hold_tracking_error_ticks)
        raise(SafetyEventKind::HoldLost, SafeLevel::ZeroTorqueDamping, i, e,
              c.hold_tracking_error_limit_rad);
    }
  }

  // Force/torque sensors and IMU: only finiteness (their plausibility is the estimator's).
  for (const ForceTorqueSample& ft : state.force_torque)
    if (ft.valid && (!ft.force_sensor.allFinite() || !ft.torque_sensor.allFinite()))
      raise(SafetyEventKind::NonFiniteState, SafeLevel::DampedHold, -1,
            std::numeric_limits<double>::quiet_NaN(), 0.0);
  const ImuSample& imu = state.imu;
  if (imu.valid && (!imu.orientation_world_imu.coeffs().allFinite() ||
                    !imu.angular_velocity_imu.allFinite() || !imu.linear_acceleration_imu.allFinite()))
    raise(SafetyEventKind::NonFiniteState, SafeLevel::DampedHold, -1,
          std::numeric_limits<double>::quiet_NaN(), 0.0);

  state_fault_now_ = (active_now_ & kPersistentStateFaults) != 0;
  // Level 1 that does not recover: the fault persists, the hold is not enough.
  if (status_.level == SafeLevel::DampedHold) {
    persist_ticks_ = state_fault_now_ ? persist_ticks_ + 1 : 0;
    if (persist_ticks_ >= c.escalate_ticks)
      raise(SafetyEventKind::FaultPersisted, SafeLevel::ZeroTorqueDamping, -1, persist_ticks_,
            c.escalate_ticks);
  }
  if (safe_applied_) ++reads_in_safe_;
}

// ---- write -------------------------------------------------------------------------------

void SafetyFilter::checkCommand(const JointCommand& desired) {
  const SafetyFilterConfig& c = limits_.config;
  if (!validMode(desired.mode))
    raise(SafetyEventKind::InvalidCommandMode, SafeLevel::DampedHold, -1,
          static_cast<double>(static_cast<uint8_t>(desired.mode)),
          static_cast<double>(static_cast<uint8_t>(ServoMode::Off)));
  const double dt = period_s_;
  for (int i = 0; i < n_; ++i) {
    const double p = desired.position[i];
    const double v = desired.velocity_ff[i];
    const double t = desired.torque_ff[i];
    if (!std::isfinite(p) || !std::isfinite(v) || !std::isfinite(t)) {
      const double bad = !std::isfinite(p) ? p : (!std::isfinite(v) ? v : t);
      raise(SafetyEventKind::NonFiniteCommand, SafeLevel::DampedHold, i, bad, 0.0);
      continue;
    }
    const double lo = limits_.position_lower[i] + c.command_position_margin_rad;
    const double hi = limits_.position_upper[i] - c.command_position_margin_rad;
    if (p < lo) raise(SafetyEventKind::PositionLimitCommand, SafeLevel::DampedHold, i, p, lo);
    if (p > hi) raise(SafetyEventKind::PositionLimitCommand, SafeLevel::DampedHold, i, p, hi);

    // Rate limits on the commanded trajectory (hrpsys checkJointCommands): compared as
    // position differences so that the limits need no division by the period.
    const double v_max = c.command_velocity_scale * limits_.velocity[i];
    const double step = std::abs(p - q_cmd_prev_[i]);
    if (step > v_max * dt)
      raise(SafetyEventKind::VelocityLimitCommand, SafeLevel::DampedHold, i, step / dt, v_max);
    if (std::abs(v) > v_max)
      raise(SafetyEventKind::VelocityLimitCommand, SafeLevel::DampedHold, i, v, v_max);
    const double second_difference = std::abs(p - 2.0 * q_cmd_prev_[i] + q_cmd_prev2_[i]);
    const double a_max = limits_.acceleration[i];
    if (second_difference > a_max * dt * dt)
      raise(SafetyEventKind::AccelerationLimitCommand, SafeLevel::DampedHold, i,
            second_difference / (dt * dt), a_max);
    const double tau_max = c.effort_scale * limits_.effort[i];
    if (std::abs(t) > tau_max)
      raise(SafetyEventKind::EffortLimitCommand, SafeLevel::DampedHold, i, t, tau_max);
  }
}

void SafetyFilter::buildSafeCommand(const JointCommand& desired) {
  safe_.stamp_ns = desired.stamp_ns;
  if (status_.level == SafeLevel::Normal) {
    // Every value was checked: pass the command through bit for bit.
    safe_.mode = desired.mode;
    safe_.position = desired.position;
    safe_.velocity_ff = desired.velocity_ff;
    safe_.torque_ff = desired.torque_ff;
    return;
  }
  safe_.mode = modeOf(status_.level);
  safe_.position = q_hold_;  // used by DampedHold; finite for the other modes
  safe_.velocity_ff.setZero();
  safe_.torque_ff.setZero();
}

HalStatus SafetyFilter::write(const JointCommand& desired, JointCommand& applied) {
  if (!initialized_) return misuse("write: call init() first");
  if (!commandSized(desired) || !commandSized(applied))
    return misuse("write: JointCommand not sized with resize(num_joints)");
  if (backend_.lifecycleState() != LifecycleState::Active) return misuse("write: not active");
  if (!have_reference_) {
    if (!have_inactive_state_) return misuse("write: no state read since configure(); read() first");
    resetHistory(q_meas_last_);
    if (status_.level == SafeLevel::Normal) q_hold_ = q_cmd_prev_;
    have_reference_ = true;
  }
  // Copy before anything else: `applied` may be the same object as `desired`.
  desired_.stamp_ns = desired.stamp_ns;
  desired_.mode = desired.mode;
  desired_.position = desired.position;
  desired_.velocity_ff = desired.velocity_ff;
  desired_.torque_ff = desired.torque_ff;

  if (status_.level == SafeLevel::Normal) checkCommand(desired_);
  buildSafeCommand(desired_);

  const HalStatus st = backend_.write(safe_, applied);
  if (st == HalStatus::Error) {
    // The backend's reason is the more useful first error.
    error_.set("safety filter: backend %.24s write: %.100s", backend_.name(), backend_.lastError());
    raise(SafetyEventKind::BackendWriteError, SafeLevel::DampedHold, -1, 0.0, 0.0);
  }
  applied_.stamp_ns = applied.stamp_ns;
  applied_.mode = applied.mode;
  applied_.position = applied.position;
  applied_.velocity_ff = applied.velocity_ff;
  applied_.torque_ff = applied.torque_ff;

  if (status_.level == SafeLevel::Normal) {
    q_cmd_prev2_ = q_cmd_prev_;
    q_cmd_prev_ = safe_.position;
    last_mode_ = safe_.mode;
  } else if (safe_.mode == modeOf(status_.level)) {
    safe_applied_ = true;
  }
  return st;
}

// ---- clear -------------------------------------------------------------------------------

ClearResult SafetyFilter::clearFault() {
  if (backend_.lifecycleState() != LifecycleState::Active) return ClearResult::NotActive;
  if (status_.level == SafeLevel::Normal) return ClearResult::NotFaulted;
  if (!safe_applied_ || reads_in_safe_ < 1) return ClearResult::NoState;
  if (state_fault_now_) return ClearResult::FaultActive;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<size_t>(i);
    if (hold_tracking_ticks_[k] > 0 || joint_invalid_ticks_[k] > 0 || joint_stale_ticks_[k] > 0)
      return ClearResult::FaultActive;
  }
  for (int i = 0; i < n_; ++i)
    if (std::abs(dq_meas_last_[i]) > limits_.config.clear_max_velocity_radps)
      return ClearResult::RobotMoving;

  status_.level = SafeLevel::Normal;
  status_.first_event = SafetyEventRecord{};
  ++status_.clear_count;
  error_.clear();
  // The next command is checked against where the robot is, not where it was sent.
  resetHistory(q_meas_last_);
  q_hold_ = q_cmd_prev_;
  std::fill(tracking_ticks_.begin(), tracking_ticks_.end(), 0);
  std::fill(hold_tracking_ticks_.begin(), hold_tracking_ticks_.end(), 0);
  persist_ticks_ = 0;
  safe_applied_ = false;
  reads_in_safe_ = 0;
  active_now_ = active_prev_ = 0;
  return ClearResult::Cleared;
}

}  // namespace softwalk::hal
