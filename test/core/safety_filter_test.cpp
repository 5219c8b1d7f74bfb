// SafetyFilter around a scripted fake backend: every check trips on its condition and not
// before (values just inside and just beyond each limit), reaches the documented tier,
// and the backend only ever receives the safe, finite command.
#include "softwalk/hal/safety_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace softwalk::hal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPeriod = 0.005;
constexpr int kJoints = 4;

/// A backend that returns a scripted state and records every command it receives. By
/// default the joints follow the last Position command exactly and every stamp advances
/// by one period per read().
class FakeHal final : public RobotHal {
 public:
  FakeHal() {
    next.resize(kJoints, 2);
    next.joint_valid.setConstant(true);
    next.imu.valid = true;
    for (auto& ft : next.force_torque) ft.valid = true;
    received.resize(kJoints);
    frozen_joint_stamp.assign(kJoints, false);
  }

  const char* name() const override { return "fake"; }
  HalStatus init(const HalDescription& desc) override {
    period_ns = std::llround(desc.control_period_s * 1e9);
    lifecycle = LifecycleState::Initialized;
    return HalStatus::Ok;
  }
  HalStatus configure() override {
    lifecycle = LifecycleState::Inactive;
    return HalStatus::Ok;
  }
  HalStatus activate() override {
    lifecycle = LifecycleState::Active;
    return HalStatus::Ok;
  }
  HalStatus deactivate() override {
    lifecycle = LifecycleState::Inactive;
    return HalStatus::Ok;
  }
  HalStatus read(RobotState& state) override {
    if (fail_read) return HalStatus::Error;
    if (advance_stamp) next.stamp_ns += period_ns;
    for (int i = 0; i < kJoints; ++i)
      if (!frozen_joint_stamp[static_cast<size_t>(i)]) next.joint_stamp_ns[i] = next.stamp_ns;
    state.stamp_ns = next.stamp_ns;
    state.joint_position = next.joint_position;
    state.joint_velocity = next.joint_velocity;
    state.joint_torque = next.joint_torque;
    state.joint_stamp_ns = next.joint_stamp_ns;
    state.joint_valid = next.joint_valid;
    state.joint_status = next.joint_status;
    for (size_t k = 0; k < state.force_torque.size(); ++k) state.force_torque[k] = next.force_torque[k];
    state.imu = next.imu;
    return HalStatus::Ok;
  }
  HalStatus write(const JointCommand& desired, JointCommand& applied) override {
    if (fail_write) return HalStatus::Error;
    ++writes;
    received.mode = desired.mode;
    received.position = desired.position;
    received.velocity_ff = desired.velocity_ff;
    received.torque_ff = desired.torque_ff;
    if (!desired.position.allFinite() || !desired.velocity_ff.allFinite() ||
        !desired.torque_ff.allFinite())
      saw_non_finite = true;
    if (static_cast<uint8_t>(desired.mode) > static_cast<uint8_t>(ServoMode::Off)) saw_invalid_mode = true;
    if (follow && desired.mode == ServoMode::Position) next.joint_position = desired.position;
    applied.mode = desired.mode;
    applied.position = desired.position;
    applied.velocity_ff = desired.velocity_ff;
    // This backend saturates its feed-forward torque at 10 Nm, to tell applied from sent.
    applied.torque_ff = desired.torque_ff.cwiseMax(-10.0).cwiseMin(10.0);
    return HalStatus::Ok;
  }
  LifecycleState lifecycleState() const override { return lifecycle; }
  const Clock& clock() const override { return clock_; }
  const char* lastError() const override { return fail_write || fail_read ? "fake failure" : ""; }

  RobotState next;
  JointCommand received;
  std::vector<bool> frozen_joint_stamp;
  int64_t period_ns = 0;
  int writes = 0;
  bool follow = true;
  bool advance_stamp = true;
  bool fail_read = false;
  bool fail_write = false;
  bool saw_non_finite = false;
  bool saw_invalid_mode = false;

 private:
  class FixedClock final : public Clock {
   public:
    int64_t nowNs() const override { return 0; }
  };
  LifecycleState lifecycle = LifecycleState::Unconfigured;
  FixedClock clock_;
};

/// Joint ranges off the origin and asymmetric; the start posture sits inside them.
SafetyLimits testLimits(const SafetyFilterConfig& config) {
  Eigen::VectorXd lower(kJoints), upper(kJoints), velocity(kJoints), effort(kJoints);
  lower << -1.0, -0.5, 0.012, -2.0;
  upper << 1.0, 0.5, 2.176, 0.3;
  velocity << 2.0, 3.0, 4.0, 5.0;
  effort << 50.0, 100.0, 150.0, kInf;  // joint 3 reports no torque
  return SafetyLimits::fromJointLimits(lower, upper, velocity, effort, config);
}

Eigen::VectorXd startPosture() {
  Eigen::VectorXd q(kJoints);
  q << 0.3, -0.2, 1.1, -1.0;
  return q;
}

SafetyFilterConfig testConfig() {
  SafetyFilterConfig c;
  c.command_position_margin_rad = 0.01;
  c.measured_position_tolerance_rad = 0.04;
  c.command_velocity_scale = 1.0;
  c.measured_velocity_scale = 1.5;
  c.acceleration_limit_radps2 = 400.0;  // 0.01 rad second difference at 5 ms
  c.effort_scale = 1.0;
  c.tracking_error_limit_rad = 0.2;
  c.tracking_error_ticks = 5;
  c.hold_tracking_error_limit_rad = 0.3;
  c.hold_tracking_error_ticks = 7;
  c.escalate_ticks = 10;
  c.joint_stale_ticks = 3;
  c.servo_fault_ticks = 8;
  c.state_stale_ticks = 3;
  c.max_stamp_gap_periods = 3.0;
  c.clear_max_velocity_radps = 0.2;
  return c;
}

struct Rig {
  explicit Rig(const SafetyFilterConfig& config = testConfig())
      : filter(fake, testLimits(config)) {
    desc.joint_names = {"j0", "j1", "j2", "j3"};
    desc.ft_sensor_frames = {"left", "right"};
    desc.control_period_s = kPeriod;
    fake.next.stamp_ns = 7'000'000'000;  // the clock does not start at zero
    fake.next.joint_position = startPosture();
    EXPECT_EQ(filter.init(desc), HalStatus::Ok);
    EXPECT_EQ(filter.configure(), HalStatus::Ok);
    EXPECT_EQ(filter.activate(), HalStatus::Ok);
    state.resize(kJoints, 2);
    command.resize(kJoints);
    applied.resize(kJoints);
    command.position = startPosture();
    EXPECT_EQ(filter.read(state), HalStatus::Ok);
  }
  /// write(command) then read(): one tick as the harness runs it, seen from the command.
  void tick() {
    EXPECT_EQ(filter.write(command, applied), HalStatus::Ok);
    EXPECT_EQ(filter.read(state), HalStatus::Ok);
  }
  /// Moves joint j's command by `step` per tick for `ticks` ticks, from rest, in at most
  /// `max_step` increments so that neither rate nor acceleration limit is involved.
  void rampJoint(int j, double target, double max_step = 0.002) {
    while (std::abs(command.position[j] - target) > 1e-12) {
      const double d = target - command.position[j];
      command.position[j] += std::clamp(d, -max_step, max_step);
      tick();
      ASSERT_EQ(filter.level(), SafeLevel::Normal) << toString(filter.status().first_event.kind);
    }
    for (int k = 0; k < 3; ++k) tick();  // come to rest
  }
  int64_t count(SafetyEventKind kind) const {
    return filter.status().event_counts[static_cast<size_t>(kind)];
  }

  FakeHal fake;
  SafetyFilter filter;
  HalDescription desc;
  RobotState state;
  JointCommand command, applied;
};

void expectHoldAt(const Rig& rig, const Eigen::VectorXd& q_hold) {
  EXPECT_EQ(rig.fake.received.mode, ServoMode::DampedHold);
  for (int i = 0; i < kJoints; ++i) EXPECT_DOUBLE_EQ(rig.fake.received.position[i], q_hold[i]) << i;
  EXPECT_TRUE(rig.fake.received.velocity_ff.isZero());
  EXPECT_TRUE(rig.fake.received.torque_ff.isZero());
}

// ---- limits and lifecycle -----------------------------------------------------------------

TEST(SafetyLimits, RejectsInvalidLimits) {
  const SafetyFilterConfig c = testConfig();
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(3, -1.0), hi = Eigen::VectorXd::Constant(3, 1.0);
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(3, 2.0), e = Eigen::VectorXd::Constant(3, 50.0);
  EXPECT_NO_THROW(SafetyLimits::fromJointLimits(lo, hi, v, e, c));
  EXPECT_THROW(SafetyLimits::fromJointLimits(lo, hi, Eigen::VectorXd::Constant(2, 2.0), e, c),
               std::invalid_argument);
  Eigen::VectorXd bad = v;
  bad[1] = 0.0;
  EXPECT_THROW(SafetyLimits::fromJointLimits(lo, hi, bad, e, c), std::invalid_argument);
  bad = e;
  bad[2] = kNaN;
  EXPECT_THROW(SafetyLimits::fromJointLimits(lo, hi, v, bad, c), std::invalid_argument);
  bad = lo;
  bad[0] = 1.5;  // lower > upper
  EXPECT_THROW(SafetyLimits::fromJointLimits(bad, hi, v, e, c), std::invalid_argument);
  SafetyFilterConfig wide = c;
  wide.command_position_margin_rad = 1.0;  // empties [-1 + 1, 1 - 1]? no: a single point is allowed
  EXPECT_NO_THROW(SafetyLimits::fromJointLimits(lo, hi, v, e, wide));
  wide.command_position_margin_rad = 1.001;
  EXPECT_THROW(SafetyLimits::fromJointLimits(lo, hi, v, e, wide), std::invalid_argument);
  SafetyFilterConfig ticks = c;
  ticks.servo_fault_ticks = 0;
  EXPECT_THROW(SafetyLimits::fromJointLimits(lo, hi, v, e, ticks), std::invalid_argument);
  // Unlimited (continuous) joints and unchecked velocity / effort are +-inf, not errors.
  EXPECT_NO_THROW(SafetyLimits::fromJointLimits(Eigen::VectorXd::Constant(3, -kInf),
                                                Eigen::VectorXd::Constant(3, kInf),
                                                Eigen::VectorXd::Constant(3, kInf),
                                                Eigen::VectorXd::Constant(3, kInf), c));
}

TEST(SafetyFilter, ForwardsLifecycleAndRejectsMisuse) {
  FakeHal fake;
  SafetyFilter filter(fake, testLimits(testConfig()));
  EXPECT_STREQ(filter.name(), "safety(fake)");
  HalDescription desc;
  desc.joint_names = {"a", "b", "c"};  // one joint short
  desc.control_period_s = kPeriod;
  EXPECT_EQ(filter.init(desc), HalStatus::Error);
  EXPECT_NE(std::string(filter.lastError()).find("3 joints"), std::string::npos) << filter.lastError();
  desc.joint_names.push_back("d");
  EXPECT_EQ(filter.init(desc), HalStatus::Ok);
  EXPECT_EQ(filter.lifecycleState(), LifecycleState::Initialized);
  EXPECT_EQ(filter.configure(), HalStatus::Ok);
  EXPECT_EQ(filter.lifecycleState(), LifecycleState::Inactive);
  EXPECT_EQ(filter.activate(), HalStatus::Ok);
  EXPECT_EQ(filter.lifecycleState(), LifecycleState::Active);

  JointCommand command, applied;
  command.resize(kJoints);
  applied.resize(kJoints);
  // No state yet: there is nothing to check the command against.
  EXPECT_EQ(filter.write(command, applied), HalStatus::Error);
  EXPECT_EQ(fake.writes, 0);
  JointCommand small;
  small.resize(2);
  EXPECT_EQ(filter.write(small, applied), HalStatus::Error);
  EXPECT_EQ(filter.deactivate(), HalStatus::Ok);
  EXPECT_EQ(filter.lifecycleState(), LifecycleState::Inactive);
}

TEST(SafetyFilter, FirstCommandIsCheckedAgainstTheMeasuredPosture) {
  Rig rig;
  // Commanding zero (inside every range) from the start posture is a jump of up to 1.1 rad.
  rig.command.position.setZero();
  rig.command.position[2] = 0.5;
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::VelocityLimitCommand);
  expectHoldAt(rig, startPosture());
}

// ---- normal operation -----------------------------------------------------------------------

TEST(SafetyFilter, SmoothWalkingLikeStreamNeverTrips) {
  Rig rig;
  rig.fake.follow = false;
  const Eigen::VectorXd q0 = startPosture();
  Eigen::VectorXd amplitude(kJoints), frequency(kJoints);
  amplitude << 0.4, 0.3, 0.7, 0.6;   // from the start posture, inside each range with the margin
  frequency << 2.2, 4.2, 2.5, 3.7;   // peak speeds 1.4, 2.0, 2.7, 3.5 rad/s: 65-90% of the limits
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 2e-4);
  Eigen::VectorXd lagged = q0;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * kPeriod;
    for (int i = 0; i < kJoints; ++i) {
      // Starts at rest (1 - cos) so the first ticks respect the acceleration limit.
      const double w = 2.0 * M_PI * frequency[i] * 0.5;
      rig.command.position[i] = q0[i] + 0.5 * amplitude[i] * (1.0 - std::cos(w * t));
    }
    ASSERT_EQ(rig.filter.write(rig.command, rig.applied), HalStatus::Ok);
    // The servo lags its command by a first-order filter (about 20 ms) with encoder noise.
    lagged += 0.2 * (rig.fake.received.position - lagged);
    for (int i = 0; i < kJoints; ++i) {
      rig.fake.next.joint_position[i] = lagged[i] + noise(rng);
      rig.fake.next.joint_velocity[i] = (rig.fake.received.position[i] - lagged[i]) * 0.2 / kPeriod;
      rig.fake.next.joint_torque[i] = 30.0 * std::sin(0.3 * k + i);
    }
    ASSERT_EQ(rig.filter.read(rig.state), HalStatus::Ok);
    ASSERT_EQ(rig.filter.level(), SafeLevel::Normal)
        << "tick " << k << ": " << toString(rig.filter.status().first_event.kind) << " joint "
        << rig.filter.status().first_event.joint << " value " << rig.filter.status().first_event.value;
    // The command reaches the backend unchanged.
    ASSERT_EQ(rig.fake.received.mode, ServoMode::Position);
    ASSERT_TRUE(rig.fake.received.position == rig.command.position);
  }
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  EXPECT_EQ(rig.filter.status().event_count, 0);
  EXPECT_STREQ(rig.filter.lastError(), "");
}

TEST(SafetyFilter, ReportsDesiredAndApplied) {
  Rig rig;
  rig.command.torque_ff[1] = 25.0;  // within the 100 Nm limit, beyond the backend's 10 Nm
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  EXPECT_DOUBLE_EQ(rig.filter.desiredCommand().torque_ff[1], 25.0);
  EXPECT_DOUBLE_EQ(rig.applied.torque_ff[1], 10.0);  // what the backend applied
  EXPECT_DOUBLE_EQ(rig.filter.appliedCommand().torque_ff[1], 10.0);
}

TEST(SafetyFilter, ControllerRequestedDampedHoldPassesWithoutAFault) {
  Rig rig;
  rig.command.mode = ServoMode::DampedHold;
  rig.fake.follow = false;
  for (int k = 0; k < 50; ++k) {
    rig.fake.next.joint_position = startPosture().array() - 0.25;  // sags in the hold
    rig.tick();
  }
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  EXPECT_EQ(rig.fake.received.mode, ServoMode::DampedHold);
}

// ---- command checks -------------------------------------------------------------------------

TEST(SafetyFilter, NonFiniteCommandNeverReachesTheBackend) {
  for (int field = 0; field < 3; ++field) {
    for (double bad : {kNaN, kInf, -kInf}) {
      Rig rig;
      rig.rampJoint(0, 0.35);
      const Eigen::VectorXd last_safe = rig.command.position;
      Eigen::VectorXd& v = field == 0 ? rig.command.position
                                      : (field == 1 ? rig.command.velocity_ff : rig.command.torque_ff);
      v[2] = bad;
      rig.tick();
      EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
      const SafetyEventRecord& e = rig.filter.status().first_event;
      EXPECT_EQ(e.kind, SafetyEventKind::NonFiniteCommand);
      EXPECT_EQ(e.joint, 2);
      expectHoldAt(rig, last_safe);
      EXPECT_FALSE(rig.fake.saw_non_finite);
      // The desired command is kept for telemetry, NaN included.
      EXPECT_FALSE(std::isfinite(rig.filter.desiredCommand().position[2] +
                                 rig.filter.desiredCommand().velocity_ff[2] +
                                 rig.filter.desiredCommand().torque_ff[2]));
    }
  }
}

TEST(SafetyFilter, InvalidModeTrips) {
  Rig rig;
  rig.command.mode = static_cast<ServoMode>(7);
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::InvalidCommandMode);
  EXPECT_FALSE(rig.fake.saw_invalid_mode);
  EXPECT_EQ(rig.fake.received.mode, ServoMode::DampedHold);
}

TEST(SafetyFilter, CommandPositionLimitWithMarginTripsOnlyBeyond) {
  for (int side : {-1, +1}) {
    Rig rig;
    const int j = 1;  // [-0.5, 0.5], margin 0.01
    const double edge = side > 0 ? 0.5 - 0.01 : -0.5 + 0.01;
    rig.rampJoint(j, edge);
    EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);  // at the edge exactly: allowed
    const Eigen::VectorXd last_safe = rig.command.position;
    rig.command.position[j] = edge + side * 1e-9;
    rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
    const SafetyEventRecord& e = rig.filter.status().first_event;
    EXPECT_EQ(e.kind, SafetyEventKind::PositionLimitCommand);
    EXPECT_EQ(e.joint, j);
    EXPECT_DOUBLE_EQ(e.limit, edge);
    expectHoldAt(rig, last_safe);
  }
}

TEST(SafetyFilter, CommandVelocityLimitOnTheStepPerTick) {
  SafetyFilterConfig c = testConfig();
  c.acceleration_limit_radps2 = kInf;  // isolate the velocity check
  for (int j = 0; j < kJoints; ++j) {
    const double v_max = testLimits(c).velocity[j];
    Rig ok(c);
    ok.command.position[j] -= 0.999 * v_max * kPeriod;
    ok.tick();
    EXPECT_EQ(ok.filter.level(), SafeLevel::Normal) << j;
    Rig over(c);
    over.command.position[j] -= 1.001 * v_max * kPeriod;
    over.tick();
    EXPECT_EQ(over.filter.level(), SafeLevel::DampedHold) << j;
    EXPECT_EQ(over.filter.status().first_event.kind, SafetyEventKind::VelocityLimitCommand);
    EXPECT_NEAR(over.filter.status().first_event.value, 1.001 * v_max, 1e-6);
    expectHoldAt(over, startPosture());
  }
}

TEST(SafetyFilter, CommandVelocityFeedForwardLimit) {
  Rig ok;
  ok.command.velocity_ff[3] = -0.999 * 5.0;
  ok.tick();
  EXPECT_EQ(ok.filter.level(), SafeLevel::Normal);
  Rig over;
  over.command.velocity_ff[3] = -1.001 * 5.0;
  over.tick();
  EXPECT_EQ(over.filter.status().first_event.kind, SafetyEventKind::VelocityLimitCommand);
  EXPECT_TRUE(over.fake.received.velocity_ff.isZero());
}

TEST(SafetyFilter, CommandAccelerationLimitOnTheSecondDifference) {
  // 400 rad/s^2 at 5 ms: a second difference of 0.01 rad. Velocity limit 4 rad/s on joint
  // 2 allows steps up to 0.02 rad, so two accelerating steps stay within it.
  const double d_max = 400.0 * kPeriod * kPeriod;
  Rig ok;
  ok.command.position[2] += 0.999 * d_max;  // from rest: second difference = step
  ok.tick();
  ok.command.position[2] += 0.999 * d_max + 0.999 * d_max;
  ok.tick();
  EXPECT_EQ(ok.filter.level(), SafeLevel::Normal);
  // Keeps a constant velocity: zero second difference, fine at any speed below the limit.
  for (int k = 0; k < 5; ++k) {
    ok.command.position[2] += 2 * 0.999 * d_max;
    ok.tick();
  }
  EXPECT_EQ(ok.filter.level(), SafeLevel::Normal);
  // Stopping dead from 2 * d_max per tick: second difference 2 * d_max.
  const Eigen::VectorXd last_safe = ok.command.position;
  ok.tick();
  EXPECT_EQ(ok.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(ok.filter.status().first_event.kind, SafetyEventKind::AccelerationLimitCommand);
  EXPECT_EQ(ok.filter.status().first_event.joint, 2);
  EXPECT_NEAR(ok.filter.status().first_event.value, 2 * 0.999 * 400.0, 1e-3);
  expectHoldAt(ok, last_safe);

  Rig over;
  over.command.position[2] += 1.001 * d_max;
  over.tick();
  EXPECT_EQ(over.filter.status().first_event.kind, SafetyEventKind::AccelerationLimitCommand);
}

TEST(SafetyFilter, CommandTorqueFeedForwardLimit) {
  Rig ok;
  ok.command.torque_ff[2] = 0.999 * 150.0;
  ok.command.torque_ff[3] = 1e6;  // joint 3 has no effort limit (+inf)
  ok.tick();
  EXPECT_EQ(ok.filter.level(), SafeLevel::Normal);
  Rig over;
  over.command.torque_ff[2] = -1.001 * 150.0;
  over.tick();
  EXPECT_EQ(over.filter.status().first_event.kind, SafetyEventKind::EffortLimitCommand);
  EXPECT_TRUE(over.fake.received.torque_ff.isZero());
}

// ---- state checks ---------------------------------------------------------------------------

TEST(SafetyFilter, NonFiniteStateTripsOnValidJointsAndSensorsOnly) {
  for (int field = 0; field < 3; ++field) {
    Rig rig;
    Eigen::VectorXd& v = field == 0 ? rig.fake.next.joint_position
                                    : (field == 1 ? rig.fake.next.joint_velocity : rig.fake.next.joint_torque);
    rig.fake.follow = false;
    v[1] = kNaN;
    rig.tick();
    EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::NonFiniteState) << field;
    EXPECT_EQ(rig.filter.status().first_event.joint, 1);
    rig.tick();
    EXPECT_FALSE(rig.fake.saw_non_finite);
    expectHoldAt(rig, startPosture());
  }
  {
    Rig rig;  // an invalid joint's values are not used: no NaN fault (only staleness counts)
    rig.fake.follow = false;
    rig.fake.next.joint_valid[1] = false;
    rig.fake.next.joint_position[1] = kNaN;
    rig.tick();
    rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  }
  {
    Rig rig;
    rig.fake.next.force_torque[1].valid = false;
    rig.fake.next.force_torque[1].torque_sensor.y() = kInf;
    rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
    rig.fake.next.force_torque[1].valid = true;
    rig.tick();
    EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::NonFiniteState);
    EXPECT_EQ(rig.filter.status().first_event.joint, -1);
  }
  {
    Rig rig;
    rig.fake.next.imu.angular_velocity_imu.z() = kNaN;
    rig.tick();
    EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::NonFiniteState);
  }
}

TEST(SafetyFilter, MeasuredPositionLimitWithTolerance) {
  for (int side : {-1, +1}) {
    const int j = 2;  // [0.012, 2.176], tolerance 0.04
    const double edge = side > 0 ? 2.176 + 0.04 : 0.012 - 0.04;
    Rig at;
    at.fake.follow = false;
    at.fake.next.joint_position[j] = edge;
    at.tick();
    EXPECT_EQ(at.filter.status().event_counts[static_cast<size_t>(SafetyEventKind::PositionLimitMeasured)], 0);
    at.fake.next.joint_position[j] = edge + side * 1e-9;
    at.tick();
    EXPECT_EQ(at.filter.level(), SafeLevel::DampedHold);
    EXPECT_EQ(at.filter.status().first_event.kind, SafetyEventKind::PositionLimitMeasured);
    EXPECT_NEAR(at.filter.status().first_event.limit, edge, 1e-12);
  }
}

TEST(SafetyFilter, MeasuredVelocityLimitWithScale) {
  for (double sign : {-1.0, 1.0}) {
    Rig rig;
    rig.fake.next.joint_velocity[0] = sign * 0.999 * 1.5 * 2.0;
    rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
    rig.fake.next.joint_velocity[0] = sign * 1.001 * 1.5 * 2.0;
    rig.tick();
    EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::VelocityLimitMeasured);
    EXPECT_DOUBLE_EQ(rig.filter.status().first_event.limit, 3.0);
  }
}

TEST(SafetyFilter, MeasuredEffortLimitWhereReported) {
  Rig rig;
  rig.fake.next.joint_torque[3] = -1e9;  // joint 3: +inf limit, torque not reported
  rig.fake.next.joint_torque[1] = -0.999 * 100.0;
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  rig.fake.next.joint_torque[1] = -1.001 * 100.0;
  rig.tick();
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::EffortLimitMeasured);
  EXPECT_EQ(rig.filter.status().first_event.joint, 1);
}

TEST(SafetyFilter, TrackingErrorNeedsNTicksInARow) {
  Rig rig;
  rig.fake.follow = false;
  const double q_cmd = rig.command.position[3];
  // Exactly at the limit for ever: fine.
  rig.fake.next.joint_position[3] = q_cmd + 0.2;
  for (int k = 0; k < 30; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  // Beyond it for N - 1 ticks, then back once: the count restarts.
  rig.fake.next.joint_position[3] = q_cmd - 0.2 - 1e-6;
  for (int k = 0; k < 4; ++k) rig.tick();
  rig.fake.next.joint_position[3] = q_cmd;
  rig.tick();
  rig.fake.next.joint_position[3] = q_cmd - 0.2 - 1e-6;
  for (int k = 0; k < 4; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  rig.tick();  // the fifth in a row
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::TrackingError);
  EXPECT_EQ(rig.filter.status().first_event.joint, 3);
  rig.tick();
  expectHoldAt(rig, startPosture());
}

TEST(SafetyFilter, JointStaleThenServoFaultTurnsServosOff) {
  Rig rig;
  rig.fake.follow = false;
  rig.fake.next.joint_valid[2] = false;
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);  // 2 < joint_stale_ticks
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::JointStale);
  EXPECT_EQ(rig.filter.status().first_event.joint, 2);
  for (int k = 3; k < 7; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);  // 7 invalid reads < servo_fault_ticks
  expectHoldAt(rig, startPosture());
  rig.tick();  // the eighth invalid read
  EXPECT_EQ(rig.filter.level(), SafeLevel::ServoOff);
  EXPECT_EQ(rig.filter.status().last_event.kind, SafetyEventKind::ServoFault);
  rig.tick();
  EXPECT_EQ(rig.fake.received.mode, ServoMode::Off);
  EXPECT_TRUE(rig.fake.received.position.allFinite());
  // Latched: the joint coming back changes nothing.
  rig.fake.next.joint_valid[2] = true;
  for (int k = 0; k < 20; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::ServoOff);
  EXPECT_EQ(rig.fake.received.mode, ServoMode::Off);
}

TEST(SafetyFilter, JointStampNotAdvancingIsStale) {
  Rig rig;
  rig.fake.frozen_joint_stamp[0] = true;
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  rig.fake.frozen_joint_stamp[0] = false;  // refreshed: count restarts
  rig.tick();
  rig.fake.frozen_joint_stamp[0] = true;
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  rig.tick();
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::JointStale);
  // Stale but valid is not a servo fault.
  for (int k = 0; k < 20; ++k) rig.tick();
  EXPECT_NE(rig.filter.level(), SafeLevel::ServoOff);
}

TEST(SafetyFilter, StateStampNotAdvancingIsStale) {
  Rig rig;
  rig.fake.advance_stamp = false;
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::StateStale);
}

TEST(SafetyFilter, LoopTimingGapBeyondKPeriods) {
  Rig rig;
  rig.fake.next.stamp_ns += 2 * rig.fake.period_ns;  // with the read's own period: 3 periods
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  rig.fake.next.stamp_ns += 2 * rig.fake.period_ns + 1;  // 3 periods + 1 ns
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::LoopTiming);
  EXPECT_GT(rig.filter.status().first_event.value, 3.0);
}

TEST(SafetyFilter, BackendErrorsAreEvents) {
  Rig rig;
  rig.fake.fail_write = true;
  EXPECT_EQ(rig.filter.write(rig.command, rig.applied), HalStatus::Error);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::BackendWriteError);
  EXPECT_NE(std::string(rig.filter.lastError()).find("fake failure"), std::string::npos);
  Rig r2;
  r2.fake.fail_read = true;
  EXPECT_EQ(r2.filter.read(r2.state), HalStatus::Error);
  EXPECT_EQ(r2.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(r2.filter.status().first_event.kind, SafetyEventKind::BackendReadError);
}

// ---- tiers ----------------------------------------------------------------------------------

TEST(SafetyFilter, HoldLostEscalatesToZeroTorqueDamping) {
  Rig rig;
  rig.fake.follow = false;
  rig.command.position[0] = kNaN;
  rig.tick();  // level 1, hold at the start posture
  ASSERT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  rig.command.position[0] = startPosture()[0];
  // The knee sags in the hold: exactly at the hold limit is fine.
  rig.fake.next.joint_position[2] = startPosture()[2] - (0.3 - 1e-9);
  for (int k = 0; k < 20; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  rig.fake.next.joint_position[2] = startPosture()[2] - 0.3 - 1e-6;
  for (int k = 0; k < 6; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  rig.tick();  // seventh in a row
  EXPECT_EQ(rig.filter.level(), SafeLevel::ZeroTorqueDamping);
  EXPECT_EQ(rig.filter.status().last_event.kind, SafetyEventKind::HoldLost);
  EXPECT_EQ(rig.filter.status().last_event.joint, 2);
  rig.tick();
  EXPECT_EQ(rig.fake.received.mode, ServoMode::ZeroTorqueDamping);
  // Level 2 is not level 3: the sag goes on, the servos stay powered.
  for (int k = 0; k < 50; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::ZeroTorqueDamping);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::NonFiniteCommand);
}

TEST(SafetyFilter, PersistentStateFaultEscalatesOnlyIfItPersists) {
  {
    Rig rig;
    rig.fake.next.joint_velocity[1] = 5.0;  // limit 1.5 * 3 = 4.5
    for (int k = 0; k < 9; ++k) rig.tick();  // the trip tick and 8 more: 9 < escalate_ticks
    EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
    rig.fake.next.joint_velocity[1] = 0.0;  // recovers in the hold
    for (int k = 0; k < 50; ++k) rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);  // latched, not escalated
  }
  {
    Rig rig;
    rig.fake.next.joint_velocity[1] = 5.0;
    for (int k = 0; k < 9; ++k) rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
    rig.tick();
    EXPECT_EQ(rig.filter.level(), SafeLevel::ZeroTorqueDamping);
    EXPECT_EQ(rig.filter.status().last_event.kind, SafetyEventKind::FaultPersisted);
    EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::VelocityLimitMeasured);
  }
}

TEST(SafetyFilter, OnlyServoFaultsReachServoOff) {
  // Every other check, held for a long time, stops at level 2 at most.
  for (int scenario = 0; scenario < 5; ++scenario) {
    Rig rig;
    rig.fake.follow = false;
    for (int k = 0; k < 300; ++k) {
      switch (scenario) {
        case 0: rig.fake.next.joint_position[0] = kNaN; break;
        case 1: rig.fake.next.joint_velocity[3] = 100.0; break;
        case 2: rig.fake.next.joint_position[1] = 3.0; break;
        case 3: rig.fake.advance_stamp = false; break;
        case 4: rig.command.position[2] = kInf; break;
      }
      rig.tick();
    }
    EXPECT_NE(rig.filter.level(), SafeLevel::Normal) << scenario;
    EXPECT_NE(rig.filter.level(), SafeLevel::ServoOff) << scenario;
    EXPECT_NE(rig.fake.received.mode, ServoMode::Off) << scenario;
  }
}

TEST(SafetyFilter, BackendJointStatusReachesItsTier) {
  // Link errors, bus-off and a servo's own safe state are level 1 and stay there (the
  // backend latches them; escalating would only punish the latch); a servo fault or an
  // unrequested power-off is level 3.
  struct Case {
    JointStatus status;
    SafetyEventKind kind;
    SafeLevel level;
  };
  const Case cases[] = {
      {JointStatus::LinkErrors, SafetyEventKind::LinkErrors, SafeLevel::DampedHold},
      {JointStatus::BusOff, SafetyEventKind::BusOff, SafeLevel::DampedHold},
      {JointStatus::ServoHold, SafetyEventKind::ServoSafeState, SafeLevel::DampedHold},
      {JointStatus::ServoFault, SafetyEventKind::ServoFault, SafeLevel::ServoOff},
      {JointStatus::ServoOff, SafetyEventKind::ServoFault, SafeLevel::ServoOff},
  };
  for (const Case& c : cases) {
    Rig rig;
    rig.tick();
    ASSERT_EQ(rig.filter.level(), SafeLevel::Normal);
    rig.fake.next.joint_status[1] = c.status;
    rig.tick();
    EXPECT_EQ(rig.filter.level(), c.level) << toString(c.status);
    EXPECT_EQ(rig.filter.status().first_event.kind, c.kind) << toString(c.status);
    EXPECT_EQ(rig.filter.status().first_event.joint, 1);
    for (int k = 0; k < 300; ++k) rig.tick();
    EXPECT_EQ(rig.filter.level(), c.level) << toString(c.status);
    EXPECT_EQ(rig.count(c.kind), 1) << "a status held for many ticks is one event";
  }
  // Stale is judged by joint_valid and the stamps alone: the status by itself trips nothing.
  Rig rig;
  rig.fake.next.joint_status[2] = JointStatus::Stale;
  for (int k = 0; k < 20; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
}

TEST(SafetyFilter, RequestedSafeStateRaisesNeverLowers) {
  Rig rig;
  rig.filter.requestSafeState(SafeLevel::ZeroTorqueDamping);
  rig.tick();
  EXPECT_EQ(rig.fake.received.mode, ServoMode::ZeroTorqueDamping);
  rig.filter.requestSafeState(SafeLevel::DampedHold);
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::ZeroTorqueDamping);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::Requested);
}

// ---- latching, counting, clearing -----------------------------------------------------------

TEST(SafetyFilter, FirstEventKeptAndEventsCountedOncePerOccurrence) {
  Rig rig;
  rig.rampJoint(1, 0.1);
  rig.fake.follow = false;
  rig.command.position[1] = 0.6;  // beyond 0.49, and a 0.5 rad step
  rig.tick();
  const SafetyEventRecord first = rig.filter.status().first_event;
  EXPECT_EQ(first.kind, SafetyEventKind::PositionLimitCommand);
  EXPECT_EQ(first.joint, 1);
  EXPECT_DOUBLE_EQ(first.value, 0.6);
  EXPECT_DOUBLE_EQ(first.limit, 0.49);
  EXPECT_EQ(first.level, SafeLevel::DampedHold);
  EXPECT_GT(first.stamp_ns, 7'000'000'000);
  EXPECT_NE(std::string(rig.filter.lastError()).find("position_limit_command joint 1 (j1)"),
            std::string::npos)
      << rig.filter.lastError();
  // Later faults: a measured velocity held 3 ticks, gone, back for 2; then a servo fault.
  rig.fake.next.joint_velocity[0] = 10.0;
  for (int k = 0; k < 3; ++k) rig.tick();
  rig.fake.next.joint_velocity[0] = 0.0;
  rig.tick();
  rig.fake.next.joint_velocity[0] = -10.0;
  for (int k = 0; k < 2; ++k) rig.tick();
  rig.fake.next.joint_velocity[0] = 0.0;
  rig.fake.next.joint_valid[3] = false;
  for (int k = 0; k < 8; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::ServoOff);
  const SafetyStatus& s = rig.filter.status();
  EXPECT_EQ(s.first_event.kind, first.kind);
  EXPECT_EQ(s.first_event.joint, first.joint);
  EXPECT_EQ(s.first_event.tick, first.tick);
  EXPECT_EQ(s.last_event.kind, SafetyEventKind::ServoFault);
  EXPECT_EQ(rig.count(SafetyEventKind::PositionLimitCommand), 1);
  EXPECT_EQ(rig.count(SafetyEventKind::VelocityLimitMeasured), 2);
  EXPECT_EQ(rig.count(SafetyEventKind::JointStale), 1);
  EXPECT_EQ(rig.count(SafetyEventKind::ServoFault), 1);
  // The 0.5 rad step also broke the rate limits in the same tick: events, not the first.
  EXPECT_EQ(rig.count(SafetyEventKind::VelocityLimitCommand), 1);
  EXPECT_EQ(rig.count(SafetyEventKind::AccelerationLimitCommand), 1);
  EXPECT_EQ(s.event_count, 7);
  EXPECT_NE(std::string(rig.filter.lastError()).find("position_limit_command"), std::string::npos);
}

TEST(SafetyFilter, LatchedUntilClearedAndClearedOnlyWhenSafe) {
  Rig rig;
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::NotFaulted);
  rig.fake.follow = false;
  rig.fake.next.joint_velocity[2] = 7.0;  // beyond 6 rad/s
  EXPECT_EQ(rig.filter.read(rig.state), HalStatus::Ok);
  ASSERT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::NoState);  // the hold was not sent yet
  rig.tick();
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::FaultActive);
  rig.fake.next.joint_velocity[2] = 0.5;  // within the limit, still moving
  rig.tick();
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::RobotMoving);
  rig.fake.next.joint_velocity[2] = 0.0;
  // Good state for a long time: still latched.
  for (int k = 0; k < 5; ++k) rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  expectHoldAt(rig, startPosture());

  // The robot came to rest away from where the hold was sent.
  Eigen::VectorXd rest = startPosture();
  rest[2] -= 0.15;
  rig.fake.next.joint_position = rest;
  rig.tick();
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::Cleared);
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::None);
  EXPECT_EQ(rig.filter.status().event_count, 1);  // counters survive the clear
  EXPECT_EQ(rig.filter.status().clear_count, 1);
  EXPECT_STREQ(rig.filter.lastError(), "");

  // The next command is checked against where the robot is: the old target is a jump.
  rig.command.position = startPosture();
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(rig.filter.status().first_event.kind, SafetyEventKind::VelocityLimitCommand);
  expectHoldAt(rig, rest);
}

TEST(SafetyFilter, ClearAfterResyncResumesNormalCommands) {
  Rig rig;
  rig.command.position[0] = kNaN;
  rig.tick();
  rig.tick();
  ASSERT_EQ(rig.filter.clearFault(), ClearResult::Cleared);
  rig.command.position = startPosture();  // where the robot is
  rig.command.position[0] += 0.005;
  rig.tick();
  EXPECT_EQ(rig.filter.level(), SafeLevel::Normal);
  EXPECT_EQ(rig.fake.received.mode, ServoMode::Position);
  EXPECT_DOUBLE_EQ(rig.fake.received.position[0], startPosture()[0] + 0.005);
}

TEST(SafetyFilter, ClearRefusedWhileHoldIsLostOrNotActive) {
  Rig rig;
  rig.fake.follow = false;
  rig.filter.requestSafeState(SafeLevel::DampedHold);
  rig.tick();
  rig.fake.next.joint_position[3] = startPosture()[3] + 0.31;  // beyond the hold limit
  rig.tick();
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::FaultActive);
  EXPECT_EQ(rig.filter.deactivate(), HalStatus::Ok);
  EXPECT_EQ(rig.filter.clearFault(), ClearResult::NotActive);
  EXPECT_EQ(rig.filter.level(), SafeLevel::DampedHold);
  // Reactivating keeps the latch.
  EXPECT_EQ(rig.filter.activate(), HalStatus::Ok);
  rig.fake.next.joint_position = startPosture();
  EXPECT_EQ(rig.filter.read(rig.state), HalStatus::Ok);  // the reference after activate()
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.fake.received.mode, ServoMode::DampedHold);
}

// ---- robustness -----------------------------------------------------------------------------

TEST(SafetyFilter, GarbageInNeverReachesTheBackend) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 19);
  const double specials[] = {kNaN, kInf, -kInf, 1e300, -1e300, 0.0};
  for (int run = 0; run < 20; ++run) {
    Rig rig;
    rig.fake.follow = run % 2 == 0;
    for (int k = 0; k < 300; ++k) {
      for (int i = 0; i < kJoints; ++i) {
        rig.command.position[i] = startPosture()[i] + 0.01 * u(rng);
        if (pick(rng) == 0) rig.command.position[i] = specials[pick(rng) % 6];
        if (pick(rng) == 0) rig.command.velocity_ff[i] = specials[pick(rng) % 6];
        if (pick(rng) == 0) rig.command.torque_ff[i] = specials[pick(rng) % 6];
        if (pick(rng) == 0) rig.fake.next.joint_position[i] = specials[pick(rng) % 6];
        if (pick(rng) == 0) rig.fake.next.joint_valid[i] = !rig.fake.next.joint_valid[i];
      }
      if (pick(rng) == 0) rig.command.mode = static_cast<ServoMode>(pick(rng) % 6);
      const HalStatus w = rig.filter.write(rig.command, rig.applied);
      ASSERT_EQ(w, HalStatus::Ok);
      ASSERT_FALSE(rig.fake.saw_non_finite) << "run " << run << " tick " << k;
      ASSERT_FALSE(rig.fake.saw_invalid_mode);
      if (rig.filter.faulted()) {
        // A faulted filter sends exactly its level's mode.
        const auto expected = static_cast<ServoMode>(static_cast<uint8_t>(rig.filter.level()));
        ASSERT_EQ(rig.fake.received.mode, expected);
      }
      ASSERT_TRUE(rig.applied.position.allFinite());
      ASSERT_EQ(rig.filter.read(rig.state), HalStatus::Ok);
    }
    EXPECT_TRUE(rig.filter.faulted());
  }
}

}  // namespace
}  // namespace softwalk::hal
