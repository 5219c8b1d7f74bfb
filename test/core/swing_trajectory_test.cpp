// Swing-foot trajectory: boundary conditions, apex, ground clearance, analytic
// derivatives against finite differences, vertical-only phases, yaw across +-pi.
#include "softwalk/swing_trajectory.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace softwalk {
namespace {

constexpr double kPi = 3.14159265358979323846;

FootPose pose(double x, double y, double z, double yaw) {
  FootPose p;
  p.position_world = Eigen::Vector3d(x, y, z);
  p.yaw_rad = yaw;
  return p;
}

// Far from the origin, rotated, on a small step up: the general case.
struct SwingCase {
  FootPose liftoff = pose(100.03, -59.9, 0.25, 0.52);
  FootPose touchdown = pose(100.25, -59.78, 0.262, 0.61);
  double duration = 0.8;
};

TEST(SwingTrajectory, RestsAtBothEndsWithExactEndPoses) {
  const SwingCase c;
  SwingTrajectory swing;
  ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, SwingTrajectoryConfig{}));

  const SwingSample start = swing.evaluate(0.0);
  const SwingSample end = swing.evaluate(c.duration);
  EXPECT_EQ(start.position_world, c.liftoff.position_world);
  EXPECT_EQ(start.yaw_rad, c.liftoff.yaw_rad);
  EXPECT_EQ(end.position_world, c.touchdown.position_world);
  EXPECT_EQ(end.yaw_rad, c.touchdown.yaw_rad);
  for (const SwingSample* s : {&start, &end}) {
    EXPECT_LT(s->velocity_world.norm(), 1e-12);
    EXPECT_LT(s->acceleration_world.norm(), 1e-12);
    EXPECT_LT(std::abs(s->yaw_rate_rad_s), 1e-12);
    EXPECT_LT(std::abs(s->yaw_acceleration_rad_s2), 1e-12);
  }
  // Just inside the ends the motion starts smoothly: velocity O(t^2), not O(t).
  const double eps = 1e-4 * c.duration;
  EXPECT_LT(swing.evaluate(eps).velocity_world.norm(), 1e-5);
  EXPECT_LT(swing.evaluate(c.duration - eps).velocity_world.norm(), 1e-5);
  // Before lift-off and after touch-down: held at rest.
  EXPECT_EQ(swing.evaluate(-1.0).position_world, c.liftoff.position_world);
  EXPECT_EQ(swing.evaluate(5.0).position_world, c.touchdown.position_world);
  EXPECT_EQ(swing.evaluate(std::numeric_limits<double>::quiet_NaN()).position_world,
            c.liftoff.position_world);
}

TEST(SwingTrajectory, ReachesTheApexAtMidSwingAndNeverGoesBelowTheGround) {
  const SwingCase c;
  SwingTrajectoryConfig config;
  config.apex_height_m = 0.05;
  SwingTrajectory swing;
  ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, config));
  const double higher = std::max(c.liftoff.position_world.z(), c.touchdown.position_world.z());
  const double lower = std::min(c.liftoff.position_world.z(), c.touchdown.position_world.z());

  const SwingSample mid = swing.evaluate(0.5 * c.duration);
  EXPECT_NEAR(mid.position_world.z(), higher + 0.05, 1e-12);
  EXPECT_NEAR(mid.velocity_world.z(), 0.0, 1e-12);

  double max_z = -1e9;
  const int n = 4000;
  for (int i = 0; i <= n; ++i) {
    const double t = c.duration * i / n;
    const SwingSample s = swing.evaluate(t);
    max_z = std::max(max_z, s.position_world.z());
    EXPECT_GE(s.position_world.z(), lower - 1e-12) << "t = " << t;
    // Up during the first half, down during the second.
    if (t < 0.5 * c.duration) {
      EXPECT_GE(s.velocity_world.z(), -1e-12) << "t = " << t;
    }
    if (t > 0.5 * c.duration) {
      EXPECT_LE(s.velocity_world.z(), 1e-12) << "t = " << t;
    }
  }
  EXPECT_NEAR(max_z, higher + 0.05, 1e-9);
  EXPECT_NEAR(swing.apexHeight(), higher + 0.05, 1e-12);
}

TEST(SwingTrajectory, VelocityAndAccelerationAreTheDerivatives) {
  const SwingCase c;
  for (double fraction : {0.0, 0.15}) {
    SwingTrajectoryConfig config;
    config.vertical_phase_fraction = fraction;
    SwingTrajectory swing;
    ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, config));
    const double h = 1e-6;
    for (int i = 1; i < 200; ++i) {
      const double t = c.duration * i / 200.0;
      const SwingSample s = swing.evaluate(t);
      const SwingSample a = swing.evaluate(t - h);
      const SwingSample b = swing.evaluate(t + h);
      const Eigen::Vector3d vel_fd = (b.position_world - a.position_world) / (2 * h);
      const Eigen::Vector3d acc_fd = (b.velocity_world - a.velocity_world) / (2 * h);
      EXPECT_LT((vel_fd - s.velocity_world).norm(), 1e-6) << "t = " << t;
      EXPECT_LT((acc_fd - s.acceleration_world).norm(), 1e-4) << "t = " << t;
      EXPECT_NEAR((b.yaw_rad - a.yaw_rad) / (2 * h), s.yaw_rate_rad_s, 1e-6);
      EXPECT_NEAR((b.yaw_rate_rad_s - a.yaw_rate_rad_s) / (2 * h), s.yaw_acceleration_rad_s2, 1e-4);
    }
  }
}

TEST(SwingTrajectory, VerticalOnlyPhasesLiftAndLandStraight) {
  const SwingCase c;
  SwingTrajectoryConfig config;
  config.vertical_phase_fraction = 0.2;
  SwingTrajectory swing;
  ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, config));
  const double vertical_s = 0.2 * c.duration;
  for (double t : {0.01, 0.5 * vertical_s, vertical_s}) {
    const SwingSample s = swing.evaluate(t);
    EXPECT_EQ(s.position_world.head<2>(), c.liftoff.position_world.head<2>()) << t;
    EXPECT_EQ(s.yaw_rad, c.liftoff.yaw_rad) << t;
    EXPECT_GT(s.position_world.z(), c.liftoff.position_world.z()) << t;  // rising
    const SwingSample e = swing.evaluate(c.duration - t);
    EXPECT_LT((e.position_world.head<2>() - c.touchdown.position_world.head<2>()).norm(), 1e-12) << t;
    EXPECT_GT(e.position_world.z(), c.touchdown.position_world.z()) << t;  // still above
  }
  // In between, the horizontal motion happens.
  const SwingSample mid = swing.evaluate(0.5 * c.duration);
  const Eigen::Vector2d halfway =
      0.5 * (c.liftoff.position_world.head<2>() + c.touchdown.position_world.head<2>());
  EXPECT_LT((mid.position_world.head<2>() - halfway).norm(), 1e-12);
}

TEST(SwingTrajectory, TurnsTheShortWayAcrossPi) {
  const FootPose a = pose(1.0, 2.0, 0.0, kPi - 0.1);
  const FootPose b = pose(1.2, 2.0, 0.0, -kPi + 0.1);
  SwingTrajectory swing;
  ASSERT_TRUE(swing.set(a, b, 1.0, SwingTrajectoryConfig{}));
  for (int i = 0; i <= 100; ++i) {
    const double yaw = swing.evaluate(i / 100.0).yaw_rad;
    EXPECT_GE(yaw, kPi - 0.1 - 1e-12);
    EXPECT_LE(yaw, kPi + 0.1 + 1e-12);
  }
  EXPECT_NEAR(swing.endYaw(), kPi + 0.1, 1e-12);
  EXPECT_NEAR(std::remainder(swing.evaluate(1.0).yaw_rad - b.yaw_rad, 2 * kPi), 0.0, 1e-12);
}

TEST(SwingTrajectory, RefusesInvalidInputAndKeepsThePreviousTrajectory) {
  const SwingCase c;
  SwingTrajectory swing;
  ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, SwingTrajectoryConfig{}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FootPose bad = c.touchdown;
  bad.position_world.x() = nan;
  EXPECT_FALSE(swing.set(c.liftoff, bad, 1.0, SwingTrajectoryConfig{}));
  EXPECT_FALSE(swing.set(c.liftoff, c.touchdown, 0.0, SwingTrajectoryConfig{}));
  EXPECT_FALSE(swing.set(c.liftoff, c.touchdown, nan, SwingTrajectoryConfig{}));
  SwingTrajectoryConfig bad_config;
  bad_config.vertical_phase_fraction = 0.5;
  EXPECT_FALSE(swing.set(c.liftoff, c.touchdown, 1.0, bad_config));
  EXPECT_EQ(swing.duration(), c.duration);
  EXPECT_EQ(swing.touchdown().position_world, c.touchdown.position_world);
}

TEST(SwingTrajectory, ConfigValidationNamesTheField) {
  SwingTrajectoryConfig config;
  config.apex_height_m = -0.01;
  try {
    validateSwingTrajectoryConfig(config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("apex_height_m"), std::string::npos) << e.what();
  }
  config = SwingTrajectoryConfig{};
  config.vertical_phase_fraction = -0.1;
  EXPECT_THROW(validateSwingTrajectoryConfig(config), std::invalid_argument);
  EXPECT_NO_THROW(validateSwingTrajectoryConfig(SwingTrajectoryConfig{}));
}

TEST(QuinticBlend, IsMonotoneFromZeroToOneWithFlatEnds) {
  double previous = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const QuinticBlend b = quinticBlend(i / 1000.0);
    EXPECT_GE(b.s, previous);
    EXPECT_GE(b.ds, 0.0);
    previous = b.s;
  }
  EXPECT_EQ(quinticBlend(0.0).s, 0.0);
  EXPECT_EQ(quinticBlend(1.0).s, 1.0);
  EXPECT_NEAR(quinticBlend(0.5).s, 0.5, 1e-15);
  EXPECT_NEAR(quinticBlend(0.5).dds, 0.0, 1e-12);  // symmetric: inflection at the middle
}

// Step adjustment: a re-target mid-swing keeps position, velocity and acceleration
// continuous, lands exactly on the new point at rest, and within max_duration_s when given.
TEST(SwingTrajectory, RetargetIsC2AndLandsOnTheNewPointAtRest) {
  const SwingCase c;
  for (double max_duration : {0.0, 0.15}) {
    SwingTrajectory swing;
    ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, SwingTrajectoryConfig{}));
    const double t0 = 0.3 * c.duration;
    const SwingSample before = swing.evaluate(t0);
    const Eigen::Vector2d target = c.touchdown.position_world.head<2>() + Eigen::Vector2d(0.12, -0.05);
    ASSERT_TRUE(swing.retarget(t0, target, 0.05, max_duration));
    const SwingSample after = swing.evaluate(t0);
    EXPECT_LT((after.position_world - before.position_world).norm(), 1e-12);
    EXPECT_LT((after.velocity_world - before.velocity_world).norm(), 1e-12);
    EXPECT_LT((after.acceleration_world - before.acceleration_world).norm(), 1e-9);
    // A second re-target from the corrected motion is continuous as well.
    const double t1 = 0.5 * c.duration;
    const SwingSample mid = swing.evaluate(t1);
    ASSERT_TRUE(swing.retarget(t1, target + Eigen::Vector2d(0.03, 0.0), 0.05, max_duration));
    const SwingSample mid2 = swing.evaluate(t1);
    EXPECT_LT((mid2.position_world - mid.position_world).norm(), 1e-12);
    EXPECT_LT((mid2.velocity_world - mid.velocity_world).norm(), 1e-12);
    EXPECT_LT((mid2.acceleration_world - mid.acceleration_world).norm(), 1e-9);
    const SwingSample end = swing.evaluate(c.duration);
    const Eigen::Vector2d final_target = target + Eigen::Vector2d(0.03, 0.0);
    EXPECT_LT((end.position_world.head<2>() - final_target).norm(), 1e-12);
    EXPECT_LT(end.velocity_world.norm(), 1e-9);
    EXPECT_EQ(swing.touchdown().position_world.head<2>(), final_target);
    // With a duration bound the horizontal motion is there by t1 + max_duration.
    if (max_duration > 0.0) {
      const SwingSample there = swing.evaluate(t1 + max_duration + 1e-9);
      EXPECT_LT((there.position_world.head<2>() - final_target).norm(), 1e-9);
      EXPECT_LT(there.velocity_world.head<2>().norm(), 1e-6);
    }
  }
}

TEST(SwingTrajectory, RetargetRefusesTooLateOrNonFinite) {
  const SwingCase c;
  SwingTrajectory swing;
  ASSERT_TRUE(swing.set(c.liftoff, c.touchdown, c.duration, SwingTrajectoryConfig{}));
  const Eigen::Vector2d target = c.touchdown.position_world.head<2>() + Eigen::Vector2d(0.1, 0.0);
  EXPECT_FALSE(swing.retarget(c.duration - 0.01, target, 0.05));
  EXPECT_FALSE(swing.retarget(0.2, Eigen::Vector2d(std::nan(""), 0.0), 0.05));
  EXPECT_EQ(swing.evaluate(c.duration).position_world, c.touchdown.position_world);
}

}  // namespace
}  // namespace softwalk
