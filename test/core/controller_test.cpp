// The controller's state machine without a simulator: the posture ramp, standing, and the
// latched failsafe.
#include "standing_robot.hpp"

#include "softwalk/config.hpp"
#include "softwalk/sim/scenario.hpp"
#include "softwalk/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace softwalk {
namespace {

using Fixture = test::StandingRobot;

TEST(Controller, RejectsARobotDescriptionTheUrdfDoesNotMatch) {
  Fixture f;
  RobotDescription robot = f.scenario.robot;
  robot.imu_frame = "no_such_frame";
  Controller c;
  EXPECT_THROW(c.init(f.model, robot, f.scenario.controller), std::invalid_argument);
  robot = f.scenario.robot;
  robot.leg_joints[0][2] = "NO_SUCH_JOINT";
  EXPECT_THROW(c.init(f.model, robot, f.scenario.controller), std::invalid_argument);
}

TEST(Controller, RampsSmoothlyFromTheStartPostureToHalfSittingThenStands) {
  Fixture f;
  ControllerConfig config = f.scenario.controller;
  config.posture_transition_s = 1.0;
  config.walk.enabled = false;
  Controller c;
  c.init(f.model, f.scenario.robot, config);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(f.model.numJoints(), 0.0).cwiseMax(f.model.jointLower());
  Eigen::VectorXd last = q0;
  double max_step = 0.0;
  for (int k = 0; k < 200; ++k) {  // 1 s
    f.standStill(k == 0 ? q0 : f.command.position, k * 5'000'000LL);
    c.update(f.state, f.command);
    max_step = std::max(max_step, (f.command.position - last).cwiseAbs().maxCoeff());
    last = f.command.position;
  }
  EXPECT_EQ(c.state(), ControllerState::Standing);
  EXPECT_LT((f.command.position - c.halfSitting()).cwiseAbs().maxCoeff(), 1e-9);
  // Minimum-jerk over 1 s: the largest step is 1.875 * range * dt / T.
  const double range = (c.halfSitting() - q0).cwiseAbs().maxCoeff();
  EXPECT_LT(max_step, 1.9 * range * 0.005);
  EXPECT_EQ(f.command.mode, hal::ServoMode::Position);
}

TEST(Controller, TiltTripsALatchedFailsafeWithDampedHold) {
  Fixture f;
  ControllerConfig config = f.scenario.controller;
  config.posture_transition_s = 0.0;
  config.walk.enabled = false;
  Controller c;
  c.init(f.model, f.scenario.robot, config);
  int64_t t = 0;
  for (int k = 0; k < 20; ++k, t += 5'000'000LL) {
    f.standStill(c.halfSitting(), t);
    c.update(f.state, f.command);
  }
  ASSERT_EQ(c.state(), ControllerState::Standing);
  // The pelvis pitches 40 degrees: beyond safety.max_tilt_deg.
  f.standStill(c.halfSitting(), t);
  f.state.imu.orientation_world_imu = Eigen::AngleAxisd(40.0 * M_PI / 180.0, Eigen::Vector3d::UnitY());
  c.update(f.state, f.command);
  EXPECT_EQ(c.state(), ControllerState::Failsafe);
  EXPECT_EQ(c.telemetry().safety_event, SafetyEvent::Tilt);
  EXPECT_EQ(f.command.mode, hal::ServoMode::DampedHold);
  // Latched: upright again changes nothing.
  for (int k = 0; k < 20; ++k) {
    t += 5'000'000LL;
    f.standStill(c.halfSitting(), t);
    c.update(f.state, f.command);
  }
  EXPECT_EQ(c.state(), ControllerState::Failsafe);
  EXPECT_EQ(f.command.mode, hal::ServoMode::DampedHold);
}

TEST(Controller, ComOutsideTheSupportTripsTheFailsafe) {
  // The tilt limit out of the way: the robot leaning sideways about its soles carries the
  // estimated COM outside the hull of the feet; beyond safety.com_support_margin_m the
  // failsafe trips on the COM, not the tilt, and latches the damped hold.
  Fixture f;
  ControllerConfig config = f.scenario.controller;
  config.posture_transition_s = 0.0;
  config.walk.enabled = false;
  config.safety.max_tilt_deg = 80.0;
  Controller c;
  c.init(f.model, f.scenario.robot, config);
  int64_t t = 0;
  auto leanTicks = [&](double roll_deg, int ticks) {
    for (int k = 0; k < ticks; ++k, t += 5'000'000LL) {
      f.standStill(c.halfSitting(), t);
      f.state.imu.orientation_world_imu = Eigen::AngleAxisd(roll_deg * M_PI / 180.0, Eigen::Vector3d::UnitX());
      c.update(f.state, f.command);
    }
  };
  leanTicks(0.0, 20);
  ASSERT_EQ(c.state(), ControllerState::Standing);
  // A small lean keeps the COM over the feet: nothing trips.
  leanTicks(2.0, 5);
  ASSERT_EQ(c.state(), ControllerState::Standing) << toString(c.telemetry().safety_event);
  EXPECT_LE(c.telemetry().com_support_distance_m, 0.0);
  // 25 degrees: z_c sin(25 deg) ~ 0.3 m sideways, far beyond the feet and the margin.
  leanTicks(25.0, 1);
  EXPECT_EQ(c.state(), ControllerState::Failsafe);
  EXPECT_EQ(c.telemetry().safety_event, SafetyEvent::ComOutsideSupport);
  EXPECT_GT(c.telemetry().com_support_distance_m, config.safety.com_support_margin_m);
  EXPECT_LT(c.telemetry().tilt_deg, config.safety.max_tilt_deg);
  EXPECT_EQ(f.command.mode, hal::ServoMode::DampedHold);
  leanTicks(0.0, 20);  // latched
  EXPECT_EQ(c.state(), ControllerState::Failsafe);
  EXPECT_EQ(f.command.mode, hal::ServoMode::DampedHold);
}

TEST(Controller, LostJointReadingsTripTheFailsafe) {
  Fixture f;
  ControllerConfig config = f.scenario.controller;
  config.posture_transition_s = 0.0;
  config.walk.enabled = false;
  Controller c;
  c.init(f.model, f.scenario.robot, config);
  int64_t t = 0;
  for (int k = 0; k < 10; ++k, t += 5'000'000LL) {
    f.standStill(c.halfSitting(), t);
    c.update(f.state, f.command);
  }
  for (int k = 0; k < config.safety.max_invalid_ticks + 5; ++k, t += 5'000'000LL) {
    f.standStill(c.halfSitting(), t);
    f.state.joint_valid.setConstant(false);
    c.update(f.state, f.command);
    EXPECT_TRUE(f.command.position.allFinite());
  }
  EXPECT_EQ(c.state(), ControllerState::Failsafe);
  EXPECT_EQ(c.telemetry().safety_event, SafetyEvent::InvalidState);
}

}  // namespace
}  // namespace softwalk
