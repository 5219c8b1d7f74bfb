// A tiny RobotHal behind the LCM bridge in the tests: every write() is one step of a
// first-order position servo per joint, so that each state follows from the commands in a
// way a test can predict, and a few knobs inject what a real backend does wrong.
//
//   Position           target = command clamped to [-kLimit, kLimit] (the backend's limit)
//   DampedHold         target = the target held when the mode was entered
//   ZeroTorqueDamping  target = where the joint is (no stiffness)
//   Off                the same
//   q += gain (target - q),  dq = delta q / period,  torque = kTorquePerRad (target - q)
// The clock counts writes (period each), like a lockstep simulator.
#pragma once

#include "softwalk/hal/robot_hal.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace softwalk::hal::test {

/// Joints J0..J<n-1>, up to 3 F/T frames, 5 ms.
inline HalDescription fakeDescription(int joints = 4, int ft = 2) {
  HalDescription d;
  for (int i = 0; i < joints; ++i) d.joint_names.push_back("J" + std::to_string(i));
  const char* frames[] = {"l_sole_ft", "r_sole_ft", "third_ft"};
  for (int s = 0; s < ft && s < 3; ++s) d.ft_sensor_frames.emplace_back(frames[s]);
  d.imu_frame = "imu";
  d.control_period_s = 0.005;
  return d;
}

class FakeJointHal final : public RobotHal {
 public:
  static constexpr double kLimit = 2.0;          ///< [rad] position limit applied by write()
  static constexpr double kTorquePerRad = 50.0;  ///< [Nm/rad]

  explicit FakeJointHal(double gain = 0.5) : gain_(gain) {}

  const char* name() const override { return "fake"; }

  HalStatus init(const HalDescription& desc) override {
    if (lifecycle_ != LifecycleState::Unconfigured && lifecycle_ != LifecycleState::Initialized)
      return fail("init: only before configure()");
    desc_ = desc;
    n_ = static_cast<int>(desc.joint_names.size());
    period_ns_ = std::llround(desc.control_period_s * 1e9);
    lifecycle_ = LifecycleState::Initialized;
    return HalStatus::Ok;
  }
  HalStatus configure() override {
    if (lifecycle_ != LifecycleState::Initialized && lifecycle_ != LifecycleState::Inactive)
      return fail("configure: call init() first");
    q_.resize(n_);
    for (int i = 0; i < n_; ++i) q_[i] = 0.1 * (i + 1);
    dq_.setZero(n_);
    target_ = q_;
    hold_ = q_;
    q_before_ = q_;
    applied_.resize(n_);
    writes_ = 0;
    mode_ = ServoMode::Off;
    lifecycle_ = LifecycleState::Inactive;
    return HalStatus::Ok;
  }
  HalStatus activate() override {
    if (lifecycle_ != LifecycleState::Inactive) return fail("activate: call configure() first");
    target_ = q_;
    mode_ = ServoMode::Position;
    lifecycle_ = LifecycleState::Active;
    return HalStatus::Ok;
  }
  HalStatus deactivate() override {
    if (lifecycle_ != LifecycleState::Active) return fail("deactivate: not active");
    mode_ = ServoMode::DampedHold;
    lifecycle_ = LifecycleState::Inactive;
    return HalStatus::Ok;
  }

  HalStatus read(RobotState& state) override {
    if (lifecycle_ != LifecycleState::Inactive && lifecycle_ != LifecycleState::Active)
      return fail("read: call configure() first");
    const int64_t now = clock_.nowNs();
    state.stamp_ns = now;
    for (int i = 0; i < n_; ++i) {
      const auto k = static_cast<size_t>(i);
      state.joint_position[i] = q_[i];
      state.joint_velocity[i] = dq_[i];
      state.joint_torque[i] = kTorquePerRad * (target_[i] - q_[i]);
      state.joint_stamp_ns[i] = now;
      state.joint_valid[i] = true;
      state.joint_status[k] = JointStatus::Ok;
    }
    if (nan_joint >= 0 && nan_joint < n_)
      state.joint_position[nan_joint] = std::numeric_limits<double>::quiet_NaN();
    for (size_t s = 0; s < state.force_torque.size(); ++s) {
      ForceTorqueSample& ft = state.force_torque[s];
      ft.force_sensor = Eigen::Vector3d(1.0 + s, -2.0, 300.0 + 10.0 * s + q_[0]);
      ft.torque_sensor = Eigen::Vector3d(0.1 * s, 0.2 + dq_[0], -0.3);
      ft.stamp_ns = now;
      ft.valid = true;
    }
    state.imu.orientation_world_imu =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * q_[0], Eigen::Vector3d::UnitY()));
    state.imu.angular_velocity_imu = Eigen::Vector3d(0.0, 0.1 * dq_[0], 0.0);
    state.imu.linear_acceleration_imu = Eigen::Vector3d(0.0, 0.0, 9.81);
    state.imu.stamp_ns = now;
    state.imu.valid = true;
    return HalStatus::Ok;
  }

  HalStatus write(const JointCommand& desired, JointCommand& applied) override {
    if (lifecycle_ != LifecycleState::Active) return fail("write: not active");
    if (write_status != HalStatus::Ok) {
      if (write_status == HalStatus::Error) error_.set("write: injected failure");
      return write_status;
    }
    if (desired.mode != mode_ && desired.mode == ServoMode::DampedHold) hold_ = target_;
    mode_ = desired.mode;
    switch (mode_) {
      case ServoMode::Position:
        for (int i = 0; i < n_; ++i) target_[i] = std::clamp(desired.position[i], -kLimit, kLimit);
        break;
      case ServoMode::DampedHold: target_ = hold_; break;
      case ServoMode::ZeroTorqueDamping:
      case ServoMode::Off: target_ = q_; break;
    }
    q_before_ = q_;
    q_ += gain_ * (target_ - q_);
    dq_ = (q_ - q_before_) / (1e-9 * static_cast<double>(period_ns_));
    ++writes_;
    applied_.stamp_ns = desired.stamp_ns;
    applied_.mode = mode_;
    applied_.position = target_;
    if (mode_ == ServoMode::Position) {
      applied_.velocity_ff = desired.velocity_ff;
      applied_.torque_ff = desired.torque_ff;
    } else {
      applied_.velocity_ff.setZero();
      applied_.torque_ff.setZero();
    }
    applied.stamp_ns = applied_.stamp_ns;
    applied.mode = applied_.mode;
    applied.position = applied_.position;
    applied.velocity_ff = applied_.velocity_ff;
    applied.torque_ff = applied_.torque_ff;
    return HalStatus::Ok;
  }

  LifecycleState lifecycleState() const override { return lifecycle_; }
  const Clock& clock() const override { return clock_; }
  const char* lastError() const override { return error_.c_str(); }

  // ---- for the tests ----------------------------------------------------------------------
  int64_t writes() const { return writes_; }
  ServoMode mode() const { return mode_; }
  const Eigen::VectorXd& q() const { return q_; }
  const JointCommand& lastApplied() const { return applied_; }

  /// What write() returns instead of Ok (Error or Deactivate), without stepping.
  HalStatus write_status = HalStatus::Ok;
  /// A joint whose position read() reports as NaN (-1: none).
  int nan_joint = -1;

 private:
  class StepClock final : public Clock {
   public:
    explicit StepClock(const FakeJointHal& hal) : hal_(hal) {}
    int64_t nowNs() const override { return hal_.writes_ * hal_.period_ns_; }

   private:
    const FakeJointHal& hal_;
  };

  HalStatus fail(const char* what) {
    error_.set("%s", what);
    return HalStatus::Error;
  }

  double gain_;
  HalDescription desc_;
  int n_ = 0;
  int64_t period_ns_ = 5'000'000;
  LifecycleState lifecycle_ = LifecycleState::Unconfigured;
  ErrorText error_;
  StepClock clock_{*this};
  Eigen::VectorXd q_, dq_, target_, hold_, q_before_;
  JointCommand applied_;
  int64_t writes_ = 0;
  ServoMode mode_ = ServoMode::Off;
};

}  // namespace softwalk::hal::test
