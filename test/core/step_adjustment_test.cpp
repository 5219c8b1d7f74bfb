// Step adjustment from the DCM: no step while the ankles can hold the DCM on the sole, a
// step in the DCM's direction beyond it, the kinematic limits, and the capture check that
// moves a far forward landing inward so the DCM stays between the feet.
#include "softwalk/step_adjustment.hpp"

#include "softwalk/geometry2d.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace softwalk {
namespace {

constexpr double kOmega = 3.44;  // HRP-4: sqrt(9.81 / 0.83)

FootPose pose(double x, double y, double yaw = 0.0) {
  FootPose p;
  p.position_world = Eigen::Vector3d(x, y, 0.0);
  p.yaw_rad = yaw;
  return p;
}

struct Case {
  StepAdjustmentConfig config;
  SoleGeometry sole;  // HRP-4: 0.224 x 0.13 m
  FootPose support = pose(0.067, -0.08);   // right foot
  FootPose planned = pose(0.133, 0.08);    // left foot's landing
  Eigen::Vector2d dcm_ref{0.067, -0.075};  // slow gait: over the support foot
  Eigen::Vector2d adjust(const Eigen::Vector2d& dcm, double remaining = 0.4) const {
    return stepAdjustment(config, dcm, dcm_ref, kOmega, remaining, Side::Left, support, planned, sole);
  }
};

TEST(StepAdjustment, NoStepWhileTheDcmIsOnTheSole) {
  const Case c;
  EXPECT_EQ(c.adjust(c.dcm_ref), Eigen::Vector2d::Zero());
  // Near the toe and near the outer edge, inside the ankle margin: still the ankles' job.
  EXPECT_EQ(c.adjust(Eigen::Vector2d(0.067 + 0.10, -0.08)), Eigen::Vector2d::Zero());
  EXPECT_EQ(c.adjust(Eigen::Vector2d(0.067, -0.08 - 0.05)), Eigen::Vector2d::Zero());
}

TEST(StepAdjustment, StepsWhereTheDcmWillBeAtTouchdown) {
  Case c;
  c.config.capture_inward = false;
  c.config.minimal_step = false;
  // 2 cm beyond the ankle's reach at the toe, 0.2 s before touch-down.
  const double toe = 0.067 + c.sole.half_length_m - c.config.ankle_margin_m;
  const Eigen::Vector2d dcm(toe + 0.02, -0.075);
  const Eigen::Vector2d d = c.adjust(dcm, 0.2);
  const double expected_x = toe + 0.02 * std::exp(kOmega * 0.2) - c.dcm_ref.x();
  EXPECT_NEAR(d.x(), expected_x, 1e-12);
  EXPECT_NEAR(d.y(), 0.0, 1e-12);
  // Longer before touch-down: it grows, up to the forward limit.
  EXPECT_GT(c.adjust(dcm, 0.4).x(), d.x());
  EXPECT_EQ(c.adjust(dcm, 2.0).x(), c.config.max_forward_m);
  // Behind the heel: a step back, within its limit.
  const double heel = 0.067 - c.sole.half_length_m + c.config.ankle_margin_m;
  EXPECT_LT(c.adjust(Eigen::Vector2d(heel - 0.02, -0.075), 0.2).x(), 0.0);
  EXPECT_EQ(c.adjust(Eigen::Vector2d(heel - 0.05, -0.075), 2.0).x(), -c.config.max_backward_m);
}

TEST(StepAdjustment, LateralStepsKeepTheLegsApartAndWithinLimits) {
  Case c;
  c.config.capture_inward = false;
  c.config.minimal_step = false;
  // Pushed outward (to the left of a left swing): out, at most max_outward_m.
  const Eigen::Vector2d outward = c.adjust(Eigen::Vector2d(0.067, -0.08 + 0.10), 0.4);
  EXPECT_GT(outward.y(), 0.0);
  EXPECT_LE(outward.y(), c.config.max_outward_m + 1e-12);
  // Pushed towards the support side: inward, never closer than min_step_width_m.
  const Eigen::Vector2d inward = c.adjust(Eigen::Vector2d(0.067, -0.08 - 0.10), 0.4);
  EXPECT_LT(inward.y(), 0.0);
  EXPECT_GE(c.planned.position_world.y() + inward.y() - c.support.position_world.y(),
            c.config.min_step_width_m - 1e-12);
  EXPECT_GE(inward.y(), -c.config.max_inward_m - 1e-12);
  // A right swing foot mirrors it.
  Case r = c;
  r.support = pose(0.067, 0.08);
  r.planned = pose(0.133, -0.08);
  r.dcm_ref = Eigen::Vector2d(0.067, 0.075);
  const Eigen::Vector2d mirrored = stepAdjustment(r.config, Eigen::Vector2d(0.067, 0.08 - 0.10), r.dcm_ref, kOmega,
                                                  0.4, Side::Right, r.support, r.planned, r.sole);
  EXPECT_NEAR(mirrored.y(), -outward.y(), 1e-12);
  EXPECT_NEAR(mirrored.x(), outward.x(), 1e-12);
}

TEST(StepAdjustment, AFarForwardLandingMovesInwardUntilTheDcmIsBetweenTheFeet) {
  Case c;
  const Eigen::Vector2d dcm(0.23, -0.09);
  c.config.minimal_step = false;
  c.config.capture_inward = false;
  const Eigen::Vector2d plain = c.adjust(dcm, 0.1);
  c.config.capture_inward = true;
  const Eigen::Vector2d captured = c.adjust(dcm, 0.1);
  EXPECT_EQ(captured.x(), plain.x());
  EXPECT_LT(captured.y(), plain.y());  // inward, towards the support foot
  // The DCM predicted at touch-down (ZMP at the toe corner) is inside the two soles' hull.
  const Eigen::Vector2d rel = dcm - c.support.position_world.head<2>();
  const Eigen::Vector2d edge(c.sole.half_length_m - c.config.ankle_margin_m,
                             -(c.sole.half_width_m - c.config.ankle_margin_m));
  const Eigen::Vector2d dcm_td = edge + (Eigen::Vector2d(rel.x(), std::max(rel.y(), edge.y())) - edge) * std::exp(kOmega * 0.1);
  const Eigen::Vector2d landing = c.planned.position_world.head<2>() + captured - c.support.position_world.head<2>();
  const geometry2d::ConvexPolygon hull = geometry2d::convexHull(
      geometry2d::makeRectangle(Eigen::Vector2d::Zero(), 0.0, c.sole.half_length_m, c.sole.half_width_m),
      geometry2d::makeRectangle(landing, 0.0, c.sole.half_length_m, c.sole.half_width_m));
  EXPECT_TRUE(geometry2d::contains(hull, dcm_td, 0.0));
  EXPECT_FALSE(geometry2d::contains(
      geometry2d::convexHull(
          geometry2d::makeRectangle(Eigen::Vector2d::Zero(), 0.0, c.sole.half_length_m, c.sole.half_width_m),
          geometry2d::makeRectangle(c.planned.position_world.head<2>() + plain - c.support.position_world.head<2>(), 0.0,
                                    c.sole.half_length_m, c.sole.half_width_m)),
      dcm_td, -c.config.capture_margin_m));
}

// Minimal step: no move while the planned landing already holds the predicted DCM (a push
// towards the swing side), and otherwise the least share of the move that does.
TEST(StepAdjustment, AMinimalStepMovesOnlyAsFarAsCaptureNeeds) {
  Case c;
  c.config.capture_inward = false;
  // Towards the swing side, just off the sole's inner edge: the left foot lands there.
  const Eigen::Vector2d inner(0.067, -0.08 + c.sole.half_width_m + 0.005);
  EXPECT_EQ(c.adjust(inner, 0.3), Eigen::Vector2d::Zero());
  c.config.minimal_step = false;
  EXPECT_GT(c.adjust(inner, 0.3).y(), 0.0);
  // Forward beyond the toe: a shorter move than the whole offset, which still captures.
  const Eigen::Vector2d ahead(0.067 + c.sole.half_length_m + 0.02, -0.075);
  const Eigen::Vector2d full = c.adjust(ahead, 0.2);
  c.config.minimal_step = true;
  const Eigen::Vector2d least = c.adjust(ahead, 0.2);
  EXPECT_GT(least.x(), 0.0);
  EXPECT_LT(least.x(), full.x());
  const double toe = c.sole.half_length_m - c.config.ankle_margin_m;
  const Eigen::Vector2d rel = ahead - c.support.position_world.head<2>();
  const Eigen::Vector2d dcm_td(toe + (rel.x() - toe) * std::exp(kOmega * 0.2), rel.y());
  const geometry2d::ConvexPolygon sole0 =
      geometry2d::makeRectangle(Eigen::Vector2d::Zero(), 0.0, c.sole.half_length_m, c.sole.half_width_m);
  const Eigen::Vector2d landing = c.planned.position_world.head<2>() + least - c.support.position_world.head<2>();
  EXPECT_TRUE(geometry2d::contains(
      geometry2d::convexHull(sole0, geometry2d::makeRectangle(landing, 0.0, c.sole.half_length_m, c.sole.half_width_m)),
      dcm_td, -c.config.capture_margin_m + 1e-3));
}

TEST(StepAdjustment, NonFiniteInputsGiveNoStepAndBadConfigsAreNamed) {
  const Case c;
  EXPECT_EQ(c.adjust(Eigen::Vector2d(std::nan(""), 0.0)), Eigen::Vector2d::Zero());
  EXPECT_EQ(c.adjust(Eigen::Vector2d(0.5, 0.0), std::nan("")), Eigen::Vector2d::Zero());
  StepAdjustmentConfig bad;
  bad.max_forward_m = -0.1;
  try {
    validateStepAdjustmentConfig(bad);
    FAIL() << "accepted a negative max_forward_m";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_forward_m"), std::string::npos);
  }
  bad = StepAdjustmentConfig{};
  bad.early_touchdown_min_progress = 1.5;
  EXPECT_THROW(validateStepAdjustmentConfig(bad), std::invalid_argument);
}

}  // namespace
}  // namespace softwalk
