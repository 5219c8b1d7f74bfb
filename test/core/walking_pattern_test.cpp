// Walking pattern generator and footstep plans: the LIPM relation of eq. (2), ZMP inside
// the support area, start and end at rest, footsteps landing where planned, online
// appending, determinism, and frame consistency far from the origin with rotated feet.
#include "softwalk/walking_pattern.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace softwalk {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfLength = 0.112;  // HRP-4 sole
constexpr double kHalfWidth = 0.065;

// A rigid planar transform plus a height offset: maps the stance frame used in a test to
// the world.
struct Frame {
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  double yaw = 0.0;
  double z = 0.0;
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
    return offset + Eigen::Rotation2Dd(yaw) * p;
  }
  Eigen::Vector2d rotate(const Eigen::Vector2d& v) const { return Eigen::Rotation2Dd(yaw) * v; }
};
const Frame kOriginFrame{};
const Frame kFarFrame{Eigen::Vector2d(100.0, -37.0), kPi / 6.0, 0.3};  // > 100 m away, 30 deg

// HRP-4 half-sitting: feet at y = +-0.08 m, in the given frame.
InitialStance halfSittingStance(const Frame& frame) {
  InitialStance stance;
  for (Side side : kSides) {
    const double y = side == Side::Left ? 0.08 : -0.08;
    FootPose& foot = stance.feet[static_cast<std::size_t>(index(side))];
    const Eigen::Vector2d p = frame.apply(Eigen::Vector2d(0.0, y));
    foot.position_world = Eigen::Vector3d(p.x(), p.y(), frame.z);
    foot.yaw_rad = frame.yaw;
  }
  return stance;
}

// The paper's experiment (VI): 4 footsteps over 20 cm, SSP 1 s, DSP 2 s. Read as: each
// footstep lands 0.2/3 m ahead of the previous one, the fourth closes the feet, so both
// feet and the COM travel 20 cm.
FootstepPlanParameters paperWalk() {
  FootstepPlanParameters p;
  p.num_steps = 4;
  p.step_length_m = 0.2 / 3.0;
  p.step_width_m = 0.16;
  p.ssp_duration_s = 1.0;
  p.dsp_duration_s = 2.0;
  p.first_swing_side = Side::Right;
  return p;
}

// Brisk: 12 steps of 0.15 m, SSP 0.8 s, DSP 0.2 s (0.15 m/s).
FootstepPlanParameters briskWalk() {
  FootstepPlanParameters p;
  p.num_steps = 12;
  p.step_length_m = 0.15;
  p.step_width_m = 0.16;
  p.ssp_duration_s = 0.8;
  p.dsp_duration_s = 0.2;
  p.first_swing_side = Side::Left;
  return p;
}

std::vector<WalkingReference> runUntilFinished(WalkingPatternGenerator& wpg, int max_ticks,
                                               int extra_ticks = 0) {
  std::vector<WalkingReference> refs;
  refs.reserve(static_cast<std::size_t>(max_ticks + extra_ticks));
  int after = -1;
  for (int k = 0; k < max_ticks + extra_ticks; ++k) {
    refs.push_back(wpg.update());
    if (after < 0 && refs.back().finished && refs.back().step_index >= 0) after = 0;
    if (after >= 0 && after++ >= extra_ticks) break;
  }
  return refs;
}

// Convex hull (counter-clockwise) of a point set, monotone chain.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

std::vector<Eigen::Vector2d> soleCorners(const FootPose& foot) {
  std::vector<Eigen::Vector2d> corners;
  const Eigen::Rotation2Dd rot(foot.yaw_rad);
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0})
      corners.push_back(foot.position_world.head<2>() +
                        rot * Eigen::Vector2d(sx * kHalfLength, sy * kHalfWidth));
  return corners;
}

// Distance from p to the boundary of a convex CCW polygon, positive inside.
double insideDistance(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i], b = poly[(i + 1) % poly.size()];
    const Eigen::Vector2d e = (b - a).normalized();
    d = std::min(d, e.x() * (p - a).y() - e.y() * (p - a).x());
  }
  return d;
}

double supportMargin(const WalkingReference& r) {
  std::vector<Eigen::Vector2d> pts;
  for (Side side : kSides) {
    const FootReference& f = r.feet[static_cast<std::size_t>(index(side))];
    if (!inContact(r.phase, side)) continue;
    const auto c = soleCorners(f.pose);
    pts.insert(pts.end(), c.begin(), c.end());
  }
  return insideDistance(convexHull(pts), r.zmp_world);
}

bool sameYaw(double a, double b, double tol) { return std::abs(std::remainder(a - b, 2 * kPi)) < tol; }

// ---------------------------------------------------------------------------------------
// Preview gains

TEST(PreviewGains, SolveTheRiccatiEquationLikeThePlainIteration) {
  const WalkingPatternConfig c;
  const PreviewGains g = computePreviewGains(c.dt_s, c.com_height_m, c.gravity_m_s2,
                                             c.zmp_error_weight, c.jerk_weight, 320);
  // Independent solution: the Riccati difference equation run to its fixed point.
  const Eigen::Matrix3d q = g.c.transpose() * c.zmp_error_weight * g.c;
  Eigen::Matrix3d p = q;
  for (int it = 0; it < 200000; ++it) {
    const double d = c.jerk_weight + g.b.dot(p * g.b);
    const Eigen::Matrix3d next = q + g.a.transpose() * p * g.a -
                                 (g.a.transpose() * p * g.b) * (g.b.transpose() * p * g.a) / d;
    const double change = (next - p).cwiseAbs().maxCoeff();
    p = next;
    if (change < 1e-13 * p.cwiseAbs().maxCoeff()) break;
  }
  EXPECT_LT((p - g.riccati).cwiseAbs().maxCoeff(), 1e-7 * p.cwiseAbs().maxCoeff());
  EXPECT_LT(g.dare_residual, 1e-10);
  // P symmetric positive definite, closed loop stable.
  EXPECT_LT((g.riccati - g.riccati.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(Eigen::LLT<Eigen::Matrix3d>(g.riccati).info(), Eigen::Success);
  EXPECT_LT(g.closed_loop.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(g.doubling_iterations, 40);
}

TEST(PreviewGains, PreviewSumEqualsThePositionFeedbackSoConstantReferencesHaveNoOffset) {
  // At rest on a constant reference r, x = [r 0 0] must give u = 0: K [1 0 0]' r =
  // (sum f_j + f_tail) r. This is what makes the walk independent of the distance to the
  // world origin.
  for (double horizon_s : {0.4, 1.6, 2.0}) {
    const int n = static_cast<int>(std::lround(horizon_s / 0.005));
    const PreviewGains g = computePreviewGains(0.005, 0.78, 9.81, 1.0, 1e-6, n);
    double sum = g.preview_tail;
    for (double f : g.preview) sum += f;
    EXPECT_NEAR(sum, g.feedback(0), 1e-9 * std::abs(g.feedback(0))) << horizon_s;
  }
}

TEST(PreviewGains, RejectsBadInputs) {
  EXPECT_THROW(computePreviewGains(0.0, 0.78, 9.81, 1.0, 1e-6, 10), std::invalid_argument);
  EXPECT_THROW(computePreviewGains(0.005, -1.0, 9.81, 1.0, 1e-6, 10), std::invalid_argument);
  EXPECT_THROW(computePreviewGains(0.005, 0.78, 9.81, 1.0, 0.0, 10), std::invalid_argument);
  EXPECT_THROW(computePreviewGains(0.005, 0.78, 9.81, 1.0, 1e-6, 0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Config

TEST(WalkingPatternConfig, ValidationNamesTheField) {
  auto expectField = [](WalkingPatternConfig c, const std::string& field) {
    try {
      WalkingPatternGenerator wpg;
      wpg.init(c, halfSittingStance(kOriginFrame));
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  WalkingPatternConfig c;
  c.com_height_m = 0.0;
  expectField(c, "com_height_m");
  c = {};
  c.dt_s = std::numeric_limits<double>::quiet_NaN();
  expectField(c, "dt_s");
  c = {};
  c.preview_horizon_s = 30.0;
  expectField(c, "preview_horizon_s");
  c = {};
  c.jerk_weight = -1.0;
  expectField(c, "jerk_weight");
  c = {};
  c.zmp_error_weight = 0.0;
  expectField(c, "zmp_error_weight");
  c = {};
  c.footstep_capacity = 1;
  expectField(c, "footstep_capacity");
  c = {};
  c.start_lead_s = -0.1;
  expectField(c, "start_lead_s");
  c = {};
  c.swing.apex_height_m = -0.02;
  expectField(c, "apex_height_m");
  c = {};
  c.settle_position_tolerance_m = 0.0;
  expectField(c, "settle_position_tolerance_m");

  InitialStance bad = halfSittingStance(kOriginFrame);
  bad.feet[0].yaw_rad = std::numeric_limits<double>::infinity();
  WalkingPatternGenerator wpg;
  EXPECT_THROW(wpg.init(WalkingPatternConfig{}, bad), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Footstep plans

TEST(FootstepPlan, ParametricWalkInTheStanceFrame) {
  for (const Frame& frame : {kOriginFrame, kFarFrame}) {
    const InitialStance stance = halfSittingStance(frame);
    const FootstepPlan plan = makeFootstepPlan(stance, paperWalk());
    ASSERT_EQ(plan.steps.size(), 4u);
    const double expected_x[] = {0.2 / 3, 0.4 / 3, 0.2, 0.2};
    Side side = Side::Right;
    for (std::size_t k = 0; k < 4; ++k) {
      const Footstep& s = plan.steps[k];
      EXPECT_EQ(s.side, side);
      const Eigen::Vector2d expected =
          frame.apply(Eigen::Vector2d(expected_x[k], side == Side::Left ? 0.08 : -0.08));
      EXPECT_LT((s.touchdown.position_world.head<2>() - expected).norm(), 1e-12) << k;
      EXPECT_NEAR(s.touchdown.position_world.z(), frame.z, 1e-15);
      EXPECT_TRUE(sameYaw(s.touchdown.yaw_rad, frame.yaw, 1e-12));
      EXPECT_EQ(s.ssp_duration_s, 1.0);
      EXPECT_EQ(s.dsp_duration_s, 2.0);
      side = other(side);
    }
    // Both feet travelled 20 cm and end side by side.
    const auto final_feet = plan.finalFeet();
    for (Side s : kSides) {
      const Eigen::Vector2d travel = final_feet[static_cast<std::size_t>(index(s))].position_world.head<2>() -
                                     stance.feet[static_cast<std::size_t>(index(s))].position_world.head<2>();
      EXPECT_LT((travel - frame.rotate(Eigen::Vector2d(0.2, 0.0))).norm(), 1e-12);
    }
    EXPECT_NEAR(plan.walkDuration(), 4 * 3.0 + 2.0, 1e-12);
  }
}

// Step width 0 (a scenario without walk.step_width_m): the stance's own width, so the
// walk scales with the robot; here a stance 0.23 m wide, rotated and far away.
TEST(FootstepPlan, WidthZeroIsTheStancesOwn) {
  for (const Frame& frame : {kOriginFrame, kFarFrame}) {
    InitialStance stance = halfSittingStance(frame);
    for (Side side : kSides) {
      const Eigen::Vector2d at = frame.apply(Eigen::Vector2d(0.0, side == Side::Left ? 0.115 : -0.115));
      stance.feet[static_cast<std::size_t>(index(side))].position_world.head<2>() = at;
    }
    FootstepPlanParameters p = paperWalk();
    p.step_width_m = 0.0;
    const FootstepPlan plan = makeFootstepPlan(stance, p);
    ASSERT_EQ(plan.steps.size(), 4u);
    for (const Footstep& s : plan.steps) {
      const double lateral = frame.rotate(Eigen::Vector2d(0.0, 1.0)).dot(s.touchdown.position_world.head<2>() - frame.offset);
      EXPECT_NEAR(lateral, s.side == Side::Left ? 0.115 : -0.115, 1e-12);
    }
  }
  // A stance with both feet on one spot has no width to take.
  InitialStance collapsed = halfSittingStance(kOriginFrame);
  collapsed.feet[0].position_world = collapsed.feet[1].position_world;
  FootstepPlanParameters p = paperWalk();
  p.step_width_m = 0.0;
  EXPECT_THROW(makeFootstepPlan(collapsed, p), std::invalid_argument);
}

TEST(FootstepPlan, ExplicitListInEitherFrameAgrees) {
  const InitialStance stance = halfSittingStance(kFarFrame);
  std::vector<FootstepSpec> local;
  FootstepSpec a;
  a.side = Side::Left;
  a.x_m = 0.1;
  a.y_m = 0.09;
  a.yaw_rad = 0.2;
  a.ssp_duration_s = 0.7;
  FootstepSpec b;
  b.side = Side::Right;
  b.x_m = 0.2;
  b.y_m = -0.07;
  b.z_m = 0.02;
  local = {a, b};
  const FootstepPlan plan_local =
      makeFootstepPlan(stance, local, FootstepFrame::InitialStance, 0.9, 0.3);

  std::vector<FootstepSpec> world = local;
  for (FootstepSpec& s : world) {
    const Eigen::Vector2d p = kFarFrame.apply(Eigen::Vector2d(s.x_m, s.y_m));
    s.x_m = p.x();
    s.y_m = p.y();
    s.yaw_rad += kFarFrame.yaw;
    s.z_m = kFarFrame.z + s.z_m.value_or(0.0);
  }
  const FootstepPlan plan_world = makeFootstepPlan(stance, world, FootstepFrame::World, 0.9, 0.3);
  ASSERT_EQ(plan_local.steps.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LT((plan_local.steps[i].touchdown.position_world - plan_world.steps[i].touchdown.position_world).norm(), 1e-12);
    EXPECT_TRUE(sameYaw(plan_local.steps[i].touchdown.yaw_rad, plan_world.steps[i].touchdown.yaw_rad, 1e-12));
  }
  EXPECT_EQ(plan_local.steps[0].ssp_duration_s, 0.7);
  EXPECT_EQ(plan_local.steps[0].dsp_duration_s, 0.3);
  EXPECT_EQ(plan_local.steps[1].ssp_duration_s, 0.9);
  EXPECT_NEAR(plan_local.steps[1].touchdown.position_world.z(), kFarFrame.z + 0.02, 1e-15);
}

TEST(FootstepPlan, RejectsInvalidPlansWithAClearMessage) {
  const InitialStance stance = halfSittingStance(kOriginFrame);
  FootstepPlanParameters p = paperWalk();
  p.num_steps = 0;
  EXPECT_THROW(makeFootstepPlan(stance, p), std::invalid_argument);
  p = paperWalk();
  p.step_width_m = -0.16;
  EXPECT_THROW(makeFootstepPlan(stance, p), std::invalid_argument);
  p = paperWalk();
  p.dsp_duration_s = 0.0;
  EXPECT_THROW(makeFootstepPlan(stance, p), std::invalid_argument);
  p = paperWalk();
  p.step_length_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(makeFootstepPlan(stance, p), std::invalid_argument);

  // A right foot landing on top of the left one.
  FootstepSpec onto_left;
  onto_left.side = Side::Right;
  onto_left.x_m = 0.01;
  onto_left.y_m = 0.08;
  try {
    makeFootstepPlan(stance, {onto_left}, FootstepFrame::InitialStance, 1.0, 1.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("step 0"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// Walking pattern: the properties of every walk

struct WalkCase {
  const char* name;
  FootstepPlanParameters params;
  Frame frame;
  double tracking_bound_m;  // |consistent ZMP - previewed reference|
};

void PrintTo(const WalkCase& c, std::ostream* os) { *os << c.name; }

class WalkProperties : public ::testing::TestWithParam<WalkCase> {};

TEST_P(WalkProperties, HoldForEveryTick) {
  const WalkCase& wc = GetParam();
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(wc.frame);
  const FootstepPlan plan = makeFootstepPlan(stance, wc.params);
  WalkingPatternGenerator wpg;
  wpg.init(config, stance, 3.0);
  ASSERT_EQ(wpg.appendFootsteps(plan.steps), static_cast<int>(plan.steps.size()));

  const int max_ticks = static_cast<int>((plan.walkDuration() + config.start_lead_s + 6.0) / config.dt_s);
  const std::vector<WalkingReference> refs = runUntilFinished(wpg, max_ticks, 400);
  ASSERT_TRUE(refs.back().finished) << "did not come to rest within 6 s after the plan";
  const double w2 = config.gravity_m_s2 / config.com_height_m;
  const double dt = config.dt_s;
  const double ground_z = wc.frame.z;

  // Start at rest above the middle of the initial feet.
  const WalkingReference& first = refs.front();
  EXPECT_EQ(first.time_s, 3.0);
  EXPECT_LT((first.com_pos_world.head<2>() - stance.midpointWorld().head<2>()).norm(), 1e-12);
  EXPECT_EQ(first.com_vel_world.norm(), 0.0);
  EXPECT_EQ(first.com_acc_world.norm(), 0.0);
  EXPECT_EQ(first.phase, StancePhase::DoubleSupport);
  EXPECT_FALSE(first.finished);

  double max_eq2 = 0.0, max_vel_fd = 0.0, max_acc_fd = 0.0, max_track = 0.0;
  double min_margin = 1e9, max_foot_vel_fd = 0.0;
  int swings = 0;
  std::size_t next_landing = 0;
  for (std::size_t k = 0; k < refs.size(); ++k) {
    const WalkingReference& r = refs[k];
    EXPECT_NEAR(r.time_s, 3.0 + static_cast<double>(k) * dt, 1e-9);
    // Eq. (2): com_acc = w^2 (com - zmp), both axes.
    max_eq2 = std::max(max_eq2, (r.com_acc_world.head<2>() -
                                 w2 * (r.com_pos_world.head<2>() - r.zmp_world)).norm());
    max_track = std::max(max_track, (r.zmp_world - r.zmp_preview_world).norm());
    EXPECT_NEAR(r.com_pos_world.z(), ground_z + config.com_height_m, 1e-12);
    EXPECT_EQ(r.com_vel_world.z(), 0.0);
    min_margin = std::min(min_margin, supportMargin(r));
    // Phase and swing bookkeeping agree.
    if (r.swinging) {
      EXPECT_EQ(r.phase, singleSupport(other(r.swing_side)));
      EXPECT_FALSE(r.feet[static_cast<std::size_t>(index(r.swing_side))].in_contact);
      EXPECT_GE(r.swing_progress, 0.0);
      EXPECT_LE(r.swing_progress, 1.0);
      EXPECT_GE(r.feet[static_cast<std::size_t>(index(r.swing_side))].pose.position_world.z(), ground_z - 1e-12);
      if (k == 0 || !refs[k - 1].swinging) {
        ++swings;
        ASSERT_LT(static_cast<std::size_t>(r.step_index), plan.steps.size());
        EXPECT_EQ(r.swing_side, plan.steps[static_cast<std::size_t>(r.step_index)].side);
      }
    } else {
      EXPECT_EQ(r.phase, StancePhase::DoubleSupport);
      EXPECT_EQ(r.swing_progress, 0.0);
    }
    // Each footstep lands exactly where the plan says, at rest.
    if (k > 0 && refs[k - 1].swinging && !r.swinging) {
      ASSERT_LT(next_landing, plan.steps.size());
      const Footstep& planned = plan.steps[next_landing];
      const FootReference& f = r.feet[static_cast<std::size_t>(index(planned.side))];
      EXPECT_TRUE(f.in_contact);
      EXPECT_EQ(f.pose.position_world, planned.touchdown.position_world) << "step " << next_landing;
      EXPECT_TRUE(sameYaw(f.pose.yaw_rad, planned.touchdown.yaw_rad, 1e-12));
      EXPECT_EQ(f.linear_velocity_world.norm(), 0.0);
      ++next_landing;
    }
    if (k > 0 && k + 1 < refs.size()) {
      const WalkingReference& a = refs[k - 1];
      const WalkingReference& b = refs[k + 1];
      max_vel_fd = std::max(max_vel_fd, ((b.com_pos_world - a.com_pos_world) / (2 * dt) - r.com_vel_world).norm());
      max_acc_fd = std::max(max_acc_fd, ((b.com_vel_world - a.com_vel_world) / (2 * dt) - r.com_acc_world).norm());
      for (Side s : kSides) {
        const std::size_t i = static_cast<std::size_t>(index(s));
        const Eigen::Vector3d fd = (b.feet[i].pose.position_world - a.feet[i].pose.position_world) / (2 * dt);
        max_foot_vel_fd = std::max(max_foot_vel_fd, (fd - r.feet[i].linear_velocity_world).norm());
        const double yaw_fd = (b.feet[i].pose.yaw_rad - a.feet[i].pose.yaw_rad) / (2 * dt);
        EXPECT_NEAR(yaw_fd, r.feet[i].yaw_rate_rad_s, 1e-3);
      }
    }
  }
  EXPECT_EQ(swings, static_cast<int>(plan.steps.size()));
  EXPECT_EQ(next_landing, plan.steps.size());
  EXPECT_LT(max_eq2, 1e-9) << "eq. (2) violated";
  EXPECT_LT(max_vel_fd, 1e-4) << "COM velocity is not the derivative of the position";
  EXPECT_LT(max_acc_fd, 5e-3) << "COM acceleration is not the derivative of the velocity";
  EXPECT_LT(max_foot_vel_fd, 2e-3) << "foot velocity is not the derivative of the position";
  EXPECT_LT(max_track, wc.tracking_bound_m) << "consistent ZMP far from the previewed reference";
  // 2 cm inside the sole (SSP) or the hull of both soles (DSP) at every tick.
  EXPECT_GT(min_margin, 0.02) << "ZMP too close to the support boundary";

  // End at rest above the middle of the final feet, and stay there.
  const auto final_feet = plan.finalFeet();
  const Eigen::Vector2d middle =
      0.5 * (final_feet[0].position_world.head<2>() + final_feet[1].position_world.head<2>());
  const WalkingReference& end = refs.back();
  EXPECT_TRUE(end.finished);
  EXPECT_EQ(end.pending_steps, 0);
  EXPECT_EQ(end.step_index, static_cast<int>(plan.steps.size()) - 1);
  EXPECT_LT((end.com_pos_world.head<2>() - middle).norm(), 1e-3);
  EXPECT_LT((end.zmp_preview_world - middle).norm(), 1e-12);
  EXPECT_LT(end.com_vel_world.norm(), 1e-3);
  EXPECT_LT(end.com_acc_world.norm(), 1e-2);
  for (Side s : kSides) {
    const std::size_t i = static_cast<std::size_t>(index(s));
    EXPECT_EQ(end.feet[i].pose.position_world, final_feet[i].position_world);
  }
  // Finished only at the end: never while a step was pending.
  for (const WalkingReference& r : refs)
    if (r.pending_steps > 0) {
      EXPECT_FALSE(r.finished);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Walks, WalkProperties,
    ::testing::Values(WalkCase{"paper", paperWalk(), kOriginFrame, 0.002},
                      WalkCase{"paper_far_rotated", paperWalk(), kFarFrame, 0.002},
                      WalkCase{"brisk", briskWalk(), kOriginFrame, 0.01},
                      WalkCase{"brisk_far_rotated", briskWalk(), kFarFrame, 0.01}),
    [](const ::testing::TestParamInfo<WalkCase>& param_info) {
      return std::string(param_info.param.name);
    });

TEST(WalkingPattern, FarRotatedWalkIsTheSameWalkMoved) {
  const WalkingPatternConfig config;
  WalkingPatternGenerator near_wpg, far_wpg;
  const InitialStance near_stance = halfSittingStance(kOriginFrame);
  const InitialStance far_stance = halfSittingStance(kFarFrame);
  near_wpg.init(config, near_stance);
  far_wpg.init(config, far_stance);
  near_wpg.appendFootsteps(makeFootstepPlan(near_stance, briskWalk()).steps);
  far_wpg.appendFootsteps(makeFootstepPlan(far_stance, briskWalk()).steps);
  double max_com = 0.0, max_zmp = 0.0, max_vel = 0.0, max_foot = 0.0;
  for (int k = 0; k < 3500; ++k) {
    const WalkingReference& a = near_wpg.update();
    const WalkingReference& b = far_wpg.update();
    max_com = std::max(max_com, (kFarFrame.apply(a.com_pos_world.head<2>()) - b.com_pos_world.head<2>()).norm());
    max_zmp = std::max(max_zmp, (kFarFrame.apply(a.zmp_world) - b.zmp_world).norm());
    max_vel = std::max(max_vel, (kFarFrame.rotate(a.com_vel_world.head<2>()) - b.com_vel_world.head<2>()).norm());
    for (Side s : kSides) {
      const std::size_t i = static_cast<std::size_t>(index(s));
      max_foot = std::max(max_foot, (kFarFrame.apply(a.feet[i].pose.position_world.head<2>()) -
                                     b.feet[i].pose.position_world.head<2>()).norm());
      max_foot = std::max(max_foot, (kFarFrame.rotate(a.feet[i].linear_velocity_world.head<2>()) -
                                     b.feet[i].linear_velocity_world.head<2>()).norm());
    }
    ASSERT_EQ(a.phase, b.phase);
  }
  EXPECT_LT(max_com, 1e-9);
  EXPECT_LT(max_zmp, 1e-9);
  EXPECT_LT(max_vel, 1e-9);
  EXPECT_LT(max_foot, 1e-9);
}

TEST(WalkingPattern, StandsStillWithoutFootsteps) {
  WalkingPatternGenerator wpg;
  const InitialStance stance = halfSittingStance(kFarFrame);
  wpg.init(WalkingPatternConfig{}, stance);
  const WalkingReference first = wpg.update();
  for (int k = 0; k < 1000; ++k) {
    const WalkingReference& r = wpg.update();
    EXPECT_EQ(r.com_pos_world, first.com_pos_world);
    EXPECT_EQ(r.com_vel_world.norm(), 0.0);
    EXPECT_EQ(r.zmp_world, first.zmp_world);
    EXPECT_EQ(r.phase, StancePhase::DoubleSupport);
    EXPECT_EQ(r.step_index, -1);
    EXPECT_TRUE(r.finished);
    EXPECT_EQ(r.feet[0].pose.position_world, stance.feet[0].position_world);
  }
  EXPECT_LT((first.com_pos_world.head<2>() - stance.midpointWorld().head<2>()).norm(), 1e-12);
}

TEST(WalkingPattern, StartingFromAnOffCentreComBlendsInWithoutAJump) {
  // The COM 4 cm behind and 1 cm beside the middle of the feet: the references start
  // there at rest and move to the middle smoothly; without the blend the ZMP reference is
  // at the middle at once and the cart-table ZMP lurches toward it.
  const InitialStance stance = halfSittingStance(kFarFrame);
  const WalkingPatternConfig config;
  const Eigen::Vector2d mid = stance.midpointWorld().head<2>();
  const Eigen::Vector2d com0 = mid + Eigen::Vector2d(-0.04, 0.01);
  const double t0 = 3.0;
  struct Run {
    double max_zmp_step = 0.0, max_com_acc = 0.0;
    WalkingReference first, last;
  };
  auto run = [&](double blend) {
    WalkingPatternGenerator wpg;
    wpg.init(config, stance);
    Run out;
    EXPECT_TRUE(wpg.resetFrom(stance, t0, com0, blend));
    out.first = wpg.update();
    WalkingReference prev = out.first;
    for (int k = 0; k < static_cast<int>(std::lround(6.0 / config.dt_s)); ++k) {
      const WalkingReference& r = wpg.update();
      out.max_zmp_step = std::max(out.max_zmp_step, (r.zmp_world - prev.zmp_world).norm());
      out.max_com_acc = std::max(out.max_com_acc, r.com_acc_world.norm());
      prev = r;
    }
    out.last = prev;
    // Bad inputs change nothing.
    EXPECT_FALSE(wpg.resetFrom(stance, t0, Eigen::Vector2d(NAN, 0.0), blend));
    EXPECT_FALSE(wpg.resetFrom(stance, t0, com0, -1.0));
    return out;
  };
  const Run blended = run(1.0);
  const Run jumped = run(0.0);
  for (const Run* r : {&blended, &jumped}) {
    // Both start at rest where the COM is and end at rest above the middle.
    EXPECT_LT((r->first.com_pos_world.head<2>() - com0).norm(), 1e-12);
    EXPECT_LT(r->first.com_vel_world.norm(), 1e-12);
    EXPECT_LT((r->last.com_pos_world.head<2>() - mid).norm(), 1e-4);
    EXPECT_TRUE(r->last.finished);
  }
  EXPECT_FALSE(blended.first.finished);
  // The blend: the cart-table ZMP moves at most ~6 mm a tick (a DSP's pace) and the COM
  // accelerates at 0.2 m/s^2; without it, twice the ZMP's pace and 1.5 times the push.
  // (reset() instead would put the COM reference 4 cm from the COM at once.)
  EXPECT_LT(blended.max_zmp_step, 7e-3);
  EXPECT_LT(blended.max_com_acc, 0.25);
  EXPECT_LT(blended.max_zmp_step, 0.5 * jumped.max_zmp_step);
  EXPECT_LT(blended.max_com_acc, 0.75 * jumped.max_com_acc);
}

// ---------------------------------------------------------------------------------------
// Online use

TEST(WalkingPattern, StepsAppendedInTimeGiveTheSameWalkBitForBit) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kFarFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, paperWalk());
  WalkingPatternGenerator all, online;
  all.init(config, stance);
  online.init(config, stance);
  all.appendFootsteps(plan.steps);
  online.appendFootstep(plan.steps[0]);
  online.appendFootstep(plan.steps[1]);
  // Step 1's SSP ends at 1.6 + 3 + 3 = 7.6 s; the preview (1.6 s) reaches it at 6.0 s.
  for (int k = 0; k < 5000; ++k) {
    const WalkingReference& a = all.update();
    const WalkingReference& b = online.update();
    if (k == 1000) {  // t = 5 s, during step 1's DSP
      ASSERT_TRUE(online.appendFootstep(plan.steps[2]));
      ASSERT_TRUE(online.appendFootstep(plan.steps[3]));
    }
    ASSERT_EQ(a.com_pos_world, b.com_pos_world) << k;
    ASSERT_EQ(a.com_acc_world, b.com_acc_world) << k;
    ASSERT_EQ(a.zmp_world, b.zmp_world) << k;
    ASSERT_EQ(a.feet[0].pose.position_world, b.feet[0].pose.position_world) << k;
    ASSERT_EQ(a.feet[1].pose.position_world, b.feet[1].pose.position_world) << k;
  }
}

// Continuity of the COM across an append: position and velocity change by what the
// previous tick's velocity and acceleration predict, the acceleration by a bounded jerk.
void expectContinuous(const std::vector<WalkingReference>& refs, double dt) {
  for (std::size_t k = 1; k < refs.size(); ++k) {
    const WalkingReference& a = refs[k - 1];
    const WalkingReference& b = refs[k];
    const Eigen::Vector3d predicted = a.com_pos_world + a.com_vel_world * dt + 0.5 * a.com_acc_world * dt * dt;
    EXPECT_LT((b.com_pos_world - predicted).norm(), 1e-5) << k;
    EXPECT_LT((b.com_vel_world - a.com_vel_world - a.com_acc_world * dt).norm(), 1e-3) << k;
    EXPECT_LT((b.com_acc_world - a.com_acc_world).norm() / dt, 25.0) << k;  // jerk [m/s^3]
  }
}

TEST(WalkingPattern, AppendJustInTimeIsSeamlessAndLateAppendPausesFirst) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kFarFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, briskWalk());
  // Step 3's SSP ends at 1.6 + 4 * 1.0 = 5.6 s. Appending the rest at 3.95 s (the preview
  // window ends at 5.55 s) is in time; at 5.3 s it is late.
  WalkingPatternGenerator full, in_time, late;
  for (WalkingPatternGenerator* w : {&full, &in_time, &late}) w->init(config, stance);
  full.appendFootsteps(plan.steps);
  for (int i = 0; i < 4; ++i) {
    in_time.appendFootstep(plan.steps[static_cast<std::size_t>(i)]);
    late.appendFootstep(plan.steps[static_cast<std::size_t>(i)]);
  }
  std::vector<WalkingReference> refs;
  double min_margin = 1e9, max_track = 0.0;
  const Eigen::Vector2d pause_middle =
      0.5 * (plan.steps[2].touchdown.position_world.head<2>() + plan.steps[3].touchdown.position_world.head<2>());
  for (int k = 0; k < 6000; ++k) {
    if (k == 790) {
      for (std::size_t i = 4; i < plan.steps.size(); ++i) ASSERT_TRUE(in_time.appendFootstep(plan.steps[i]));
    }
    if (k == 1060) {
      for (std::size_t i = 4; i < plan.steps.size(); ++i) ASSERT_TRUE(late.appendFootstep(plan.steps[i]));
    }
    const WalkingReference& a = full.update();
    const WalkingReference& b = in_time.update();
    ASSERT_EQ(a.com_pos_world, b.com_pos_world) << k;
    ASSERT_EQ(a.zmp_world, b.zmp_world) << k;

    refs.push_back(late.update());
    const WalkingReference& r = refs.back();
    min_margin = std::min(min_margin, supportMargin(r));
    max_track = std::max(max_track, (r.zmp_world - r.zmp_preview_world).norm());
    // The previewed stop after step 3 is kept (its DSP ends at 5.8 s), then the robot
    // waits at the middle of the feet until 5.3 s + start lead.
    if (r.time_s >= 5.8 && r.time_s < 5.3 + config.start_lead_s - 1e-9) {
      EXPECT_EQ(r.phase, StancePhase::DoubleSupport) << r.time_s;
      EXPECT_EQ(r.step_index, 3) << r.time_s;
      EXPECT_LT((r.zmp_preview_world - pause_middle).norm(), 1e-12) << r.time_s;
    }
    if (r.time_s > 5.3 + config.start_lead_s + 1e-9 && r.time_s < 7.0) {
      EXPECT_EQ(r.step_index, 4) << r.time_s;
    }
    if (r.finished && r.step_index >= 0) break;
  }
  ASSERT_TRUE(refs.back().finished);
  expectContinuous(refs, config.dt_s);
  EXPECT_GT(min_margin, 0.02);
  EXPECT_LT(max_track, 0.01);  // the same bound as an uninterrupted brisk walk
  const auto final_feet = plan.finalFeet();
  const Eigen::Vector2d middle =
      0.5 * (final_feet[0].position_world.head<2>() + final_feet[1].position_world.head<2>());
  EXPECT_LT((refs.back().com_pos_world.head<2>() - middle).norm(), 1e-3);
  EXPECT_EQ(refs.back().step_index, static_cast<int>(plan.steps.size()) - 1);
}

TEST(WalkingPattern, StepsAfterComingToRestStartAgainAfterTheLead) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kOriginFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, briskWalk());
  WalkingPatternGenerator wpg;
  wpg.init(config, stance);
  wpg.appendFootstep(plan.steps[0]);
  wpg.appendFootstep(plan.steps[1]);
  std::vector<WalkingReference> refs = runUntilFinished(wpg, 4000);
  ASSERT_TRUE(refs.back().finished);
  const double t_append = wpg.nextTime();
  ASSERT_TRUE(wpg.appendFootstep(plan.steps[2]));
  ASSERT_TRUE(wpg.appendFootstep(plan.steps[3]));
  bool swung = false;
  for (int k = 0; k < 4000; ++k) {
    refs.push_back(wpg.update());
    const WalkingReference& r = refs.back();
    if (r.time_s < t_append + config.start_lead_s - 1e-9) {
      EXPECT_EQ(r.phase, StancePhase::DoubleSupport);
      EXPECT_EQ(r.step_index, 1);  // the weight shift of step 2 has not begun
    }
    swung = swung || r.swinging;
    if (r.finished && r.pending_steps == 0 && swung) break;
  }
  ASSERT_TRUE(refs.back().finished);
  expectContinuous(refs, config.dt_s);
  EXPECT_EQ(refs.back().feet[index(plan.steps[3].side)].pose.position_world,
            plan.steps[3].touchdown.position_world);
}

TEST(WalkingPattern, QueueCapacityIsHonouredAndFreedAsStepsComplete) {
  WalkingPatternConfig config;
  config.footstep_capacity = 4;
  const InitialStance stance = halfSittingStance(kOriginFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, briskWalk());
  WalkingPatternGenerator wpg;
  wpg.init(config, stance);
  EXPECT_EQ(wpg.appendFootsteps(plan.steps), 4);
  EXPECT_FALSE(wpg.appendFootstep(plan.steps[4]));
  EXPECT_EQ(wpg.queuedSteps(), 4);
  // Keep the queue topped up while walking: all 12 steps get walked.
  std::size_t next = 4;
  std::vector<WalkingReference> refs;
  for (int k = 0; k < 8000; ++k) {
    while (next < plan.steps.size() && wpg.appendFootstep(plan.steps[next])) ++next;
    refs.push_back(wpg.update());
    EXPECT_LE(wpg.queuedSteps(), 4);
    if (refs.back().finished && next == plan.steps.size()) break;
  }
  EXPECT_EQ(next, plan.steps.size());
  ASSERT_TRUE(refs.back().finished);
  EXPECT_EQ(refs.back().step_index, 11);
  const auto final_feet = plan.finalFeet();
  EXPECT_EQ(refs.back().feet[0].pose.position_world, final_feet[0].position_world);
  EXPECT_EQ(refs.back().feet[1].pose.position_world, final_feet[1].position_world);
}

TEST(WalkingPattern, RefusesInvalidFootstepsWithoutChangingAnything) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kOriginFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, paperWalk());
  WalkingPatternGenerator wpg;
  wpg.init(config, stance);
  Footstep bad = plan.steps[0];
  bad.touchdown.position_world.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(wpg.appendFootstep(bad));
  bad = plan.steps[0];
  bad.ssp_duration_s = config.dt_s;  // shorter than two ticks
  EXPECT_FALSE(wpg.appendFootstep(bad));
  bad = plan.steps[0];
  bad.dsp_duration_s = 0.0;
  EXPECT_FALSE(wpg.appendFootstep(bad));
  EXPECT_EQ(wpg.queuedSteps(), 0);
  EXPECT_TRUE(wpg.update().finished);

  WalkingPatternGenerator uninitialised;
  EXPECT_FALSE(uninitialised.appendFootstep(plan.steps[0]));
  EXPECT_FALSE(uninitialised.reset(stance, 0.0));
}

TEST(WalkingPattern, SameInputsGiveBitIdenticalOutputs) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kFarFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, briskWalk());
  WalkingPatternGenerator a, b;
  a.init(config, stance, 12.5);
  b.init(config, stance, 12.5);
  a.appendFootsteps(plan.steps);
  b.appendFootsteps(plan.steps);
  for (int k = 0; k < 3500; ++k) {
    const WalkingReference& ra = a.update();
    const WalkingReference& rb = b.update();
    ASSERT_EQ(ra.time_s, rb.time_s);
    ASSERT_EQ(ra.com_pos_world, rb.com_pos_world);
    ASSERT_EQ(ra.com_vel_world, rb.com_vel_world);
    ASSERT_EQ(ra.com_acc_world, rb.com_acc_world);
    ASSERT_EQ(ra.zmp_world, rb.zmp_world);
    ASSERT_EQ(ra.zmp_preview_world, rb.zmp_preview_world);
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_EQ(ra.feet[i].pose.position_world, rb.feet[i].pose.position_world);
      ASSERT_EQ(ra.feet[i].linear_velocity_world, rb.feet[i].linear_velocity_world);
    }
  }
  // reset() replays the same walk.
  a.reset(stance, 12.5);
  a.appendFootsteps(plan.steps);
  WalkingPatternGenerator c;
  c.init(config, stance, 12.5);
  c.appendFootsteps(plan.steps);
  for (int k = 0; k < 3500; ++k) ASSERT_EQ(a.update().com_pos_world, c.update().com_pos_world) << k;
}

TEST(WalkingPattern, TurningStepsKeepYawContinuousAcrossPi) {
  // Feet facing almost -x (yaw near pi), turning through +-pi while stepping in place.
  Frame frame{Eigen::Vector2d(-20.0, 55.0), kPi - 0.05, 0.0};
  const InitialStance stance = halfSittingStance(frame);
  std::vector<FootstepSpec> specs;
  const double turn = 0.1;
  for (int k = 0; k < 4; ++k) {
    FootstepSpec s;
    s.side = k % 2 == 0 ? Side::Left : Side::Right;
    const double yaw = turn * (k / 2 + 1);
    const double y = s.side == Side::Left ? 0.08 : -0.08;
    s.x_m = -std::sin(yaw) * y;
    s.y_m = std::cos(yaw) * y;
    s.yaw_rad = yaw;
    specs.push_back(s);
  }
  const FootstepPlan plan = makeFootstepPlan(stance, specs, FootstepFrame::InitialStance, 0.8, 0.4);
  WalkingPatternGenerator wpg;
  wpg.init(WalkingPatternConfig{}, stance);
  ASSERT_EQ(wpg.appendFootsteps(plan.steps), 4);
  const auto refs = runUntilFinished(wpg, 4000);
  ASSERT_TRUE(refs.back().finished);
  for (std::size_t k = 1; k < refs.size(); ++k)
    for (std::size_t i = 0; i < 2; ++i)
      EXPECT_LT(std::abs(refs[k].feet[i].pose.yaw_rad - refs[k - 1].feet[i].pose.yaw_rad), 0.01) << k;
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_TRUE(sameYaw(refs.back().feet[i].pose.yaw_rad, frame.yaw + 0.2, 1e-12));
}

// Step adjustment: the landing of the swing under way moves, and every later step with
// it, so the walk ends where the plan shifted by the same amount ends.
TEST(WalkingPattern, ShiftingTheLandingMovesTheRestOfTheWalkWithIt) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kOriginFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, paperWalk());
  WalkingPatternGenerator wpg;
  wpg.init(config, stance);
  ASSERT_EQ(wpg.appendFootsteps(plan.steps), 4);
  const Eigen::Vector2d delta(0.08, 0.03);
  Footstep step;
  FootPose support;
  double remaining = 0.0;
  EXPECT_FALSE(wpg.shiftCurrentLanding(delta, 0.1));  // no swing yet
  bool shifted = false;
  int swing_index = -1;
  Eigen::Vector2d landed = Eigen::Vector2d::Zero();
  std::vector<WalkingReference> refs;
  for (int k = 0; k < 6000; ++k) {
    if (!shifted && wpg.currentSwing(step, support, remaining) && step.side == plan.steps[1].side &&
        remaining < 0.5) {
      ASSERT_TRUE(wpg.shiftCurrentLanding(delta, 0.1));
      shifted = true;
      swing_index = static_cast<int>(index(step.side));
    }
    refs.push_back(wpg.update());
    if (shifted && !refs.back().swinging && landed.isZero())
      landed = refs.back().feet[static_cast<std::size_t>(swing_index)].pose.position_world.head<2>();
  }
  ASSERT_TRUE(shifted);
  EXPECT_LT((landed - (plan.steps[1].touchdown.position_world.head<2>() + delta)).norm(), 1e-12);
  for (Side side : kSides) {
    const FootPose& last = plan.steps[side == plan.steps[3].side ? 3 : 2].touchdown;
    EXPECT_LT((wpg.plannedFinalFeet()[static_cast<std::size_t>(index(side))].position_world.head<2>() -
               (last.position_world.head<2>() + delta)).norm(), 1e-12);
  }
  EXPECT_TRUE(refs.back().finished);
  const Eigen::Vector2d mid_end = 0.5 * (plan.steps[2].touchdown.position_world.head<2>() +
                                         plan.steps[3].touchdown.position_world.head<2>()) + delta;
  EXPECT_LT((refs.back().com_pos_world.head<2>() - mid_end).norm(), 2e-3);
  expectContinuous(refs, config.dt_s);
}

// Early touch-down: the swing ends at the next tick where the foot was found, and the
// rest of the walk comes earlier by the swing time left.
TEST(WalkingPattern, AnEarlyTouchdownEndsTheSwingAndBringsTheWalkForward) {
  const WalkingPatternConfig config;
  const InitialStance stance = halfSittingStance(kOriginFrame);
  const FootstepPlan plan = makeFootstepPlan(stance, paperWalk());
  WalkingPatternGenerator early, nominal;
  early.init(config, stance);
  nominal.init(config, stance);
  early.appendFootsteps(plan.steps);
  nominal.appendFootsteps(plan.steps);
  auto lastSwingStart = [](WalkingPatternGenerator& wpg, double remaining_at_cut, Eigen::Vector2d found,
                           double* cut_time, Eigen::Vector2d* landed) {
    double last_start = -1.0;
    bool was_swinging = false, cut = false;
    Footstep step;
    FootPose support;
    double remaining = 0.0;
    for (int k = 0; k < 6000; ++k) {
      if (!cut && remaining_at_cut > 0.0 && wpg.currentSwing(step, support, remaining) && step.side == Side::Left &&
          remaining <= remaining_at_cut) {
        *cut_time = wpg.nextTime();
        Eigen::Vector2d shift;
        EXPECT_TRUE(wpg.touchdownNow(found, &shift));
        EXPECT_LT((shift - (found - step.touchdown.position_world.head<2>())).norm(), 1e-12);
        cut = true;
      }
      const WalkingReference& r = wpg.update();
      if (cut && landed->isZero()) {
        EXPECT_FALSE(r.swinging);
        EXPECT_EQ(r.phase, StancePhase::DoubleSupport);
        *landed = r.feet[static_cast<std::size_t>(index(Side::Left))].pose.position_world.head<2>();
      }
      if (r.swinging && !was_swinging) last_start = r.time_s;
      was_swinging = r.swinging;
    }
    return last_start;
  };
  ASSERT_EQ(plan.steps[1].side, Side::Left);
  const Eigen::Vector2d found = plan.steps[1].touchdown.position_world.head<2>() + Eigen::Vector2d(-0.02, 0.01);
  double cut_time = 0.0, unused = 0.0;
  Eigen::Vector2d landed = Eigen::Vector2d::Zero(), none = Eigen::Vector2d::Zero();
  const double early_last = lastSwingStart(early, 0.3, found, &cut_time, &landed);
  const double nominal_last = lastSwingStart(nominal, 0.0, found, &unused, &none);
  EXPECT_LT((landed - found).norm(), 1e-12);
  // The cut came 0.3 s (to a tick) before the planned touch-down: the last swing too.
  EXPECT_NEAR(nominal_last - early_last, 0.3, config.dt_s + 1e-9);
  Footstep step;
  FootPose support;
  double remaining = 0.0;
  EXPECT_FALSE(early.currentSwing(step, support, remaining));
  EXPECT_FALSE(early.touchdownNow(found));  // no swing under way
}

}  // namespace
}  // namespace softwalk
