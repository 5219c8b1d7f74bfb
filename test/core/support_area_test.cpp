// The support area of the reference's feet (support_area.hpp), checked against the sole
// rectangles computed in each sole's own frame, with yawed feet far from the origin; and
// the controller's use of it (telemetry) and of its model (config() stays the user's).
#include "softwalk/sim/scenario.hpp"
#include "softwalk/support_area.hpp"

#include "standing_robot.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace softwalk {
namespace {

using Eigen::Vector2d;
using geometry2d::ConvexPolygon;

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d solePose(double x, double y, double z, double yaw, double pitch = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

EstimatorOutput estimateWith(const Eigen::Isometry3d& left, const Eigen::Isometry3d& right) {
  EstimatorOutput est;
  est.foot[static_cast<size_t>(index(Side::Left))].sole_pose_world = left;
  est.foot[static_cast<size_t>(index(Side::Right))].sole_pose_world = right;
  return est;
}

// World point of the sole-frame ground point (u, v) of a sole at heading yaw.
Vector2d soleToWorld(const Eigen::Isometry3d& X, double yaw, double u, double v) {
  return X.translation().head<2>() + Vector2d(std::cos(yaw) * u - std::sin(yaw) * v,
                                              std::sin(yaw) * u + std::cos(yaw) * v);
}

std::array<Vector2d, 4> corners(const Eigen::Isometry3d& X, double yaw, const SoleGeometry& sole) {
  const double hl = sole.half_length_m, hw = sole.half_width_m;
  return {soleToWorld(X, yaw, -hl, -hw), soleToWorld(X, yaw, hl, -hw), soleToWorld(X, yaw, hl, hw),
          soleToWorld(X, yaw, -hl, hw)};
}

const SoleGeometry kSole{0.112, 0.065, 0.7};

TEST(SupportArea, SingleSupportIsTheSupportSoleRectangle) {
  // Far from the origin and yawed: the rectangle must come from the sole's own axes.
  const double yaw = 0.7;
  const Eigen::Isometry3d left = solePose(100.0, -3.0, 0.02, yaw, 0.1);
  const Eigen::Isometry3d right = solePose(100.3, -3.4, 0.0, -0.4);
  const ConvexPolygon p = supportPolygon(StancePhase::LeftSupport, estimateWith(left, right), kSole);
  ASSERT_EQ(p.size, 4);
  EXPECT_NEAR(geometry2d::signedArea(p), 4.0 * kSole.half_length_m * kSole.half_width_m, 1e-9);
  const double hl = kSole.half_length_m, hw = kSole.half_width_m;
  for (double su : {-1.0, 1.0}) {
    for (double sv : {-1.0, 1.0}) {
      EXPECT_TRUE(geometry2d::contains(p, soleToWorld(left, yaw, 0.99 * su * hl, 0.99 * sv * hw)));
      EXPECT_FALSE(geometry2d::contains(p, soleToWorld(left, yaw, 1.01 * su * hl, 0.5 * sv * hw)));
      EXPECT_FALSE(geometry2d::contains(p, soleToWorld(left, yaw, 0.5 * su * hl, 1.01 * sv * hw)));
    }
  }
  // The swing foot is not part of it.
  EXPECT_FALSE(geometry2d::contains(p, right.translation().head<2>()));

  const ConvexPolygon q = supportPolygon(StancePhase::RightSupport, estimateWith(left, right), kSole);
  ASSERT_EQ(q.size, 4);
  EXPECT_TRUE(geometry2d::contains(q, right.translation().head<2>()));
  EXPECT_FALSE(geometry2d::contains(q, left.translation().head<2>()));
}

TEST(SupportArea, DoubleSupportHullContainsBothSoles) {
  const Eigen::Isometry3d left = solePose(100.05, 0.1, 0.0, 0.3);
  const Eigen::Isometry3d right = solePose(99.9, -0.12, 0.0, -0.5);
  const ConvexPolygon p = supportPolygon(StancePhase::DoubleSupport, estimateWith(left, right), kSole);
  ASSERT_GE(p.size, 4);
  EXPECT_GT(geometry2d::signedArea(p), 4.0 * kSole.half_length_m * kSole.half_width_m);
  for (const auto& [X, yaw] : {std::pair{left, 0.3}, std::pair{right, -0.5}}) {
    for (const Vector2d& c : corners(X, yaw, kSole)) EXPECT_TRUE(geometry2d::contains(p, c, 1e-9));
  }
  // Between the feet (not in either sole) is supported in double support.
  EXPECT_TRUE(geometry2d::contains(p, 0.5 * (left.translation() + right.translation()).head<2>()));
  // Every hull vertex is a sole corner.
  for (int i = 0; i < p.size; ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& [X, yaw] : {std::pair{left, 0.3}, std::pair{right, -0.5}}) {
      for (const Vector2d& c : corners(X, yaw, kSole)) nearest = std::min(nearest, (c - p[i]).norm());
    }
    EXPECT_LT(nearest, 1e-12) << "vertex " << i;
  }
}

TEST(SupportArea, BoundingBoxContainsAndTouchesThePolygon) {
  for (double yaw_l : {0.0, 0.4, kPi / 2.0, 2.5, -3.0}) {
    for (double yaw_r : {0.0, -0.7, kPi}) {
      const Eigen::Isometry3d left = solePose(100.0, 20.1, 0.0, yaw_l);
      const Eigen::Isometry3d right = solePose(100.2, 19.8, 0.0, yaw_r);
      const EstimatorOutput est = estimateWith(left, right);
      for (StancePhase phase :
           {StancePhase::DoubleSupport, StancePhase::LeftSupport, StancePhase::RightSupport}) {
        const ConvexPolygon p = supportPolygon(phase, est, kSole);
        const SupportBox box = supportBoundingBox(phase, est, kSole);
        ASSERT_TRUE(box.valid);
        ASSERT_GE(p.size, 4);
        Vector2d lo = p[0], hi = p[0];
        for (int i = 0; i < p.size; ++i) {
          EXPECT_TRUE((p[i].array() >= box.min_world.array() - 1e-12).all());
          EXPECT_TRUE((p[i].array() <= box.max_world.array() + 1e-12).all());
          lo = lo.cwiseMin(p[i]);
          hi = hi.cwiseMax(p[i]);
        }
        // Tight: the box is the polygon's, not a conservative one.
        EXPECT_NEAR(lo.x(), box.min_world.x(), 1e-12);
        EXPECT_NEAR(lo.y(), box.min_world.y(), 1e-12);
        EXPECT_NEAR(hi.x(), box.max_world.x(), 1e-12);
        EXPECT_NEAR(hi.y(), box.max_world.y(), 1e-12);
      }
    }
  }
}

TEST(SupportArea, NoFootInContactGivesNoArea) {
  // No StancePhase names a flight phase; any other value of the underlying type has
  // neither foot in contact.
  const auto flight = static_cast<StancePhase>(7);
  ASSERT_FALSE(inContact(flight, Side::Left));
  ASSERT_FALSE(inContact(flight, Side::Right));
  const EstimatorOutput est = estimateWith(solePose(1.0, 0.1, 0.0, 0.2), solePose(1.0, -0.1, 0.0, 0.2));
  EXPECT_TRUE(supportPolygon(flight, est, kSole).empty());
  const SupportBox box = supportBoundingBox(flight, est, kSole);
  EXPECT_FALSE(box.valid);
  EXPECT_TRUE(box.min_world.array().isNaN().all());
  EXPECT_TRUE(box.max_world.array().isNaN().all());
}

TEST(SupportArea, BoundingBoxIgnoresANonFiniteSole) {
  // A NaN pose gives no bound (as in the log): the other foot's box, or NaN if alone.
  Eigen::Isometry3d bad = solePose(1.0, 0.1, 0.0, 0.0);
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Isometry3d good = solePose(1.0, -0.1, 0.0, 0.0);
  const EstimatorOutput est = estimateWith(bad, good);
  const SupportBox both = supportBoundingBox(StancePhase::DoubleSupport, est, kSole);
  EXPECT_TRUE(both.valid);
  EXPECT_DOUBLE_EQ(both.min_world.x(), 1.0 - kSole.half_length_m);
  EXPECT_DOUBLE_EQ(both.max_world.y(), 0.1 + kSole.half_width_m);  // y of the NaN-x foot
  const SupportBox alone = supportBoundingBox(StancePhase::LeftSupport, est, kSole);
  EXPECT_FALSE(alone.valid);
  EXPECT_TRUE(std::isnan(alone.min_world.x()) && std::isnan(alone.max_world.x()));
  EXPECT_DOUBLE_EQ(alone.min_world.y(), 0.1 - kSole.half_width_m);
}

TEST(SupportArea, TiltOfKnownRotations) {
  EXPECT_EQ(tiltDeg(Eigen::Matrix3d::Identity()), 0.0);
  for (double deg : {1.0, 10.0, 45.0, 90.0, 135.0}) {
    const double rad = deg * kPi / 180.0;
    EXPECT_NEAR(tiltDeg(Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitX()).toRotationMatrix()), deg, 1e-9);
    // Yaw does not tilt: the same roll after any heading.
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
    EXPECT_NEAR(tiltDeg(R), deg, 1e-9);
  }
  EXPECT_NEAR(tiltDeg(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY()).toRotationMatrix()), 180.0, 1e-9);
  // R(2, 2) a rounding above 1 still gives 0, not NaN.
  Eigen::Matrix3d above = Eigen::Matrix3d::Identity();
  above(2, 2) = 1.0 + 1e-15;
  EXPECT_EQ(tiltDeg(above), 0.0);
}

TEST(SupportArea, YawOfAHeadingIgnoresPitch) {
  for (double yaw : {0.0, 0.3, -1.2, 2.9, -3.1}) {
    EXPECT_NEAR(yawOf(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix()), yaw, 1e-12);
    EXPECT_NEAR(yawOf(solePose(0.0, 0.0, 0.0, yaw, 0.4).linear()), yaw, 1e-12);
  }
}

using ControllerFixture = test::StandingRobot;

TEST(ControllerModel, ConfigStaysTheUsersAndTheModelHoldsTheDerivedValues) {
  ControllerFixture f;
  const ControllerConfig& user = f.scenario.controller;
  ASSERT_TRUE(std::isnan(user.stabilizer.zmp_com.poles.back().real())) << "the scenario writes -omega";
  Controller c;
  c.init(f.model, f.scenario.robot, user);

  const ControllerConfig& config = c.config();
  EXPECT_TRUE(std::isnan(config.stabilizer.zmp_com.poles.back().real()));
  EXPECT_EQ(config.wpg.com_height_m, user.wpg.com_height_m);
  EXPECT_EQ(config.stabilizer.mass_kg, user.stabilizer.mass_kg);
  EXPECT_EQ(config.stabilizer.admittance.nominal_force_z_N, user.stabilizer.admittance.nominal_force_z_N);

  const ControllerModel& m = c.model();
  EXPECT_EQ(m.control_period_s, user.control_period_s);
  EXPECT_GT(m.com_height_m, 0.5);
  EXPECT_LT(m.com_height_m, 1.0);
  EXPECT_EQ(m.total_mass_kg, f.model.totalMass());
  EXPECT_DOUBLE_EQ(m.omega_rad_s * m.omega_rad_s, m.gravity_mps2 / m.com_height_m);
  EXPECT_EQ(m.nominal_force_z_N, 0.5 * f.model.totalMass() * m.gravity_mps2);
  EXPECT_EQ(m.stabilizer.zmp_com.poles.back(), std::complex<double>(-m.omega_rad_s, 0.0));
  EXPECT_EQ(m.stabilizer.zmp_com.poles.front(), user.stabilizer.zmp_com.poles.front());
  EXPECT_EQ(m.wpg.com_height_m, m.com_height_m);
  EXPECT_EQ(m.stabilizer.zmp_com.com_height_m, m.com_height_m);
  EXPECT_EQ(m.stabilizer.mass_kg, m.total_mass_kg);
  EXPECT_EQ(m.stabilizer.admittance.nominal_force_z_N, m.nominal_force_z_N);
  EXPECT_EQ(m.stabilizer.distribution.sole_half_length_m, f.scenario.robot.sole.half_length_m);
  EXPECT_EQ(m.stabilizer.distribution.sole_half_width_m, f.scenario.robot.sole.half_width_m);
  for (double dt : {m.wpg.dt_s, m.stabilizer.zmp_com.dt_s, m.stabilizer.admittance.dt_s, m.ik.dt_s,
                    m.estimator.control_period_s}) {
    EXPECT_EQ(dt, user.control_period_s);
  }
  // The nominal stance: feet midpoint at the origin, soles on z = 0.
  const Eigen::Vector3d mid = m.nominal_stance.midpointWorld();
  EXPECT_NEAR(mid.x(), 0.0, 1e-12);
  EXPECT_NEAR(mid.y(), 0.0, 1e-12);
  EXPECT_NEAR(std::min(m.nominal_sole_world[0].translation().z(), m.nominal_sole_world[1].translation().z()),
              0.0, 1e-12);
  EXPECT_EQ(&c.halfSitting(), &m.half_sitting);
}

TEST(ControllerModel, TelemetryCarriesTheTicksSupportArea) {
  ControllerFixture f;
  ControllerConfig config = f.scenario.controller;
  config.posture_transition_s = 0.0;
  config.walk.enabled = false;
  Controller c;
  c.init(f.model, f.scenario.robot, config);
  int64_t t = 0;
  for (int k = 0; k < 20; ++k, t += 5'000'000) {
    f.standStill(c.halfSitting(), t);
    c.update(f.state, f.command);
  }
  ASSERT_EQ(c.state(), ControllerState::Standing);
  const ControllerTelemetry& tel = c.telemetry();
  const ConvexPolygon expected = supportPolygon(tel.reference.phase, c.estimate(), c.model().sole);
  ASSERT_EQ(tel.support_world.size, expected.size);
  for (int i = 0; i < expected.size; ++i) EXPECT_EQ(tel.support_world[i], expected[i]);
  ASSERT_TRUE(tel.support_box_world.valid);
  // Standing in half-sitting: the COM is over the double support area.
  const Vector2d com = c.estimate().com_pos_world.head<2>();
  EXPECT_TRUE(geometry2d::contains(tel.support_world, com));
  EXPECT_TRUE((com.array() > tel.support_box_world.min_world.array()).all());
  EXPECT_TRUE((com.array() < tel.support_box_world.max_world.array()).all());
}

TEST(ControllerModel, AMissizedCommandIsNotResizedButHeld) {
  ControllerFixture f;
  Controller c;
  c.init(f.model, f.scenario.robot, f.scenario.controller);
  f.standStill(c.halfSitting(), 0);
  hal::JointCommand small;
  small.resize(3);
  c.update(f.state, small);
  EXPECT_EQ(small.position.size(), 3);
  EXPECT_EQ(small.mode, hal::ServoMode::DampedHold);
}

}  // namespace
}  // namespace softwalk
