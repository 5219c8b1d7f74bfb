// The online ZMP-lag estimator recovers the lag of a first-order ZMP response, follows a
// change of it, stays where it is without excitation, and never pairs samples across a gap.
#include "softwalk/zmp_lag_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace softwalk {
namespace {

constexpr double kDt = 0.005;

// A commanded ZMP that sways like a walk: a 0.5 Hz sine of 5 cm with a step every 1.5 s.
double command(int k) {
  const double t = k * kDt;
  return 0.05 * std::sin(2.0 * M_PI * 0.5 * t) + (static_cast<int>(t / 1.5) % 2 == 0 ? 0.02 : -0.02);
}

// The plant of eq. (3), sampled exactly: p[k+1] = a p[k] + (1 - a) u[k].
struct FirstOrderZmp {
  double lag_s;
  double p = 0.0;
  void step(double u) {
    const double a = std::exp(-kDt / lag_s);
    p = a * p + (1.0 - a) * u;
  }
};

ZmpLagEstimatorConfig config() {
  ZmpLagEstimatorConfig c;
  c.dt_s = kDt;
  return c;
}

TEST(ZmpLagEstimator, RecoversTheLagOfAFirstOrderZmpFromTheWrongStart) {
  for (const double start : {0.0275, 0.11, 1.0}) {
    for (const double lag : {0.02, 0.06, 0.2}) {
      ZmpLagEstimatorConfig c = config();
      c.initial_lag_s = start;
      ZmpLagEstimator est;
      ASSERT_TRUE(est.configure(c));
      FirstOrderZmp plant{lag};
      for (int k = 0; k < 600; ++k) {  // 3 s
        const double u = command(k);
        est.update(plant.p, u, true);
        plant.step(u);
      }
      EXPECT_NEAR(est.lag_s(), lag, 1e-3 * lag) << "start " << start << ", lag " << lag;
      EXPECT_TRUE(est.confident());
      EXPECT_LT(est.lag_standard_error_s(), 0.05 * lag);
    }
  }
}

TEST(ZmpLagEstimator, NoisyMeasurementsStillGiveTheLagToTenPercent) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.001);  // 1 mm, as the F/T-based ZMP
  ZmpLagEstimator est;
  ASSERT_TRUE(est.configure(config()));
  FirstOrderZmp plant{0.05};
  for (int k = 0; k < 2000; ++k) {
    const double u = command(k);
    est.update(plant.p + noise(rng), u, true);
    plant.step(u);
  }
  // Noise on the regressor biases least squares towards a smaller pole (errors in
  // variables); at 1 mm against a 5 cm sway the bias stays within 10 %.
  EXPECT_NEAR(est.lag_s(), 0.05, 0.005);
}

TEST(ZmpLagEstimator, FollowsALagThatChangesWithinThreeSeconds) {
  ZmpLagEstimator est;
  ASSERT_TRUE(est.configure(config()));
  FirstOrderZmp plant{0.03};
  int k = 0;
  for (; k < 1000; ++k) {  // 5 s at 0.03 s
    const double u = command(k);
    est.update(plant.p, u, true);
    plant.step(u);
  }
  ASSERT_NEAR(est.lag_s(), 0.03, 1e-3);
  plant.lag_s = 0.09;  // softer servos, say
  for (; k < 1000 + 600; ++k) {  // 3 s more
    const double u = command(k);
    est.update(plant.p, u, true);
    plant.step(u);
  }
  EXPECT_NEAR(est.lag_s(), 0.09, 0.1 * 0.09);
}

TEST(ZmpLagEstimator, WithoutExcitationTheEstimateStaysAndConfidenceFades) {
  ZmpLagEstimator est;
  ASSERT_TRUE(est.configure(config()));
  FirstOrderZmp plant{0.04};
  int k = 0;
  for (; k < 600; ++k) {
    const double u = command(k);
    est.update(plant.p, u, true);
    plant.step(u);
  }
  ASSERT_TRUE(est.confident());
  // Standing: the ZMP sits on its command (plus a little noise far below the threshold).
  // The first sample still pairs with the last step of the sway.
  est.update(0.01, 0.01, true);
  const double learnt = est.lag_s();
  for (int i = 0; i < 4000; ++i) {
    const double u = 0.01;
    EXPECT_EQ(est.update(u + 1e-4 * std::sin(0.3 * i), u, true), ZmpLagSample::PoorExcitation);
  }
  EXPECT_EQ(est.lag_s(), learnt);  // frozen, bit for bit
  EXPECT_FALSE(est.confident());   // 20 s later the evidence has faded
}

TEST(ZmpLagEstimator, InvalidSamplesBreakThePairing) {
  ZmpLagEstimator est;
  ASSERT_TRUE(est.configure(config()));
  FirstOrderZmp plant{0.04};
  for (int k = 0; k < 600; ++k) {
    const double u = command(k);
    est.update(plant.p, u, true);
    plant.step(u);
  }
  const double learnt = est.lag_s();
  // A foot lifts: the ZMP jumps while invalid. The first valid sample after the gap has
  // nothing to pair with; nothing moves the estimate.
  EXPECT_EQ(est.update(0.3, 0.0, false), ZmpLagSample::Invalid);
  EXPECT_EQ(est.update(std::nan(""), 0.0, true), ZmpLagSample::Invalid);
  EXPECT_EQ(est.update(0.2, 0.0, true), ZmpLagSample::NoPrevious);
  EXPECT_EQ(est.lag_s(), learnt);
}

TEST(ZmpLagEstimator, ConfigurationIsChecked) {
  ZmpLagEstimator est;
  ZmpLagEstimatorConfig c = config();
  EXPECT_TRUE(est.configure(c));
  for (auto bad : {+[](ZmpLagEstimatorConfig& x) { x.dt_s = 0.0; },
                   +[](ZmpLagEstimatorConfig& x) { x.forgetting = 1.5; },
                   +[](ZmpLagEstimatorConfig& x) { x.forgetting = 0.0; },
                   +[](ZmpLagEstimatorConfig& x) { x.initial_lag_s = 5.0; },
                   +[](ZmpLagEstimatorConfig& x) { x.min_lag_s = 0.0; },
                   +[](ZmpLagEstimatorConfig& x) { x.max_lag_s = x.min_lag_s; },
                   +[](ZmpLagEstimatorConfig& x) { x.initial_variance = -1.0; },
                   +[](ZmpLagEstimatorConfig& x) { x.min_excitation_m = std::nan(""); }}) {
    ZmpLagEstimatorConfig b = c;
    bad(b);
    EXPECT_FALSE(est.configure(b));
    EXPECT_EQ(est.config().dt_s, c.dt_s);  // the previous configuration stays
  }
}

TEST(ZmpLagEstimator, BoundsTheReportedLag) {
  ZmpLagEstimatorConfig c = config();
  c.max_lag_s = 0.5;
  ZmpLagEstimator est;
  ASSERT_TRUE(est.configure(c));
  FirstOrderZmp plant{3.0};  // far slower than the bound
  for (int k = 0; k < 2000; ++k) {
    const double u = command(k);
    est.update(plant.p, u, true);
    plant.step(u);
  }
  EXPECT_DOUBLE_EQ(est.lag_s(), 0.5);
}

// The adaptation law: T_p* = clamp(ratio x estimate), approached at the log-rate bound,
// held without confidence, and a start outside the bounds comes in without a jump.
TEST(ZmpLagAdaptation, MovesTowardsTheRatioTimesTheEstimateAtTheRateBound) {
  ZmpLagAdaptationConfig c;
  c.enabled = true;
  c.design_ratio_x = 10.0;
  c.design_ratio_y = 5.0;
  ASSERT_TRUE(c.valid());
  const double step = c.max_log_rate_per_s * kDt;
  // Each axis its own ratio: y settles at 5 x 0.03 s.
  double ty = 0.15 * 1.001;
  for (int k = 0; k < 10; ++k) ty = adaptZmpLag(c, 1, ty, 0.03, true, kDt);
  EXPECT_DOUBLE_EQ(ty, 0.15);
  // From 1 s towards 10 x 0.03 s = 0.3 s: one tick is exactly the rate bound in ln T_p.
  double tp = adaptZmpLag(c, 0, 1.0, 0.03, true, kDt);
  EXPECT_NEAR(std::log(1.0 / tp), step, 1e-12);
  // ln(1 / 0.3) = 1.2 at 1 / s: there within 1.25 s, and stays.
  tp = 1.0;
  int ticks = 0;
  while (std::abs(tp - 0.3) > 1e-12 && ticks < 10000) {
    tp = adaptZmpLag(c, 0, tp, 0.03, true, kDt);
    ++ticks;
  }
  EXPECT_NEAR(ticks * kDt, std::log(1.0 / 0.3) / c.max_log_rate_per_s, 2 * kDt);
  EXPECT_DOUBLE_EQ(adaptZmpLag(c, 0, tp, 0.03, true, kDt), tp);
  // Not confident, or an unusable estimate: held.
  EXPECT_EQ(adaptZmpLag(c, 0, 0.4, 0.03, false, kDt), 0.4);
  EXPECT_EQ(adaptZmpLag(c, 0, 0.4, std::nan(""), true, kDt), 0.4);
  EXPECT_EQ(adaptZmpLag(c, 0, 0.4, -0.01, true, kDt), 0.4);
  // The bounds clamp the target...
  tp = 0.3;
  for (int k = 0; k < 2000; ++k) tp = adaptZmpLag(c, 0, tp, 1.0, true, kDt);
  EXPECT_DOUBLE_EQ(tp, c.max_lag_s);
  for (int k = 0; k < 2000; ++k) tp = adaptZmpLag(c, 0, tp, 1e-4, true, kDt);
  EXPECT_DOUBLE_EQ(tp, c.min_lag_s);
  // ...and a start below them (0.0275 s < min 0.05 s) comes up at the rate bound.
  tp = adaptZmpLag(c, 0, 0.0275, 1e-4, true, kDt);
  EXPECT_NEAR(std::log(tp / 0.0275), step, 1e-12);
}

TEST(ZmpLagAdaptation, ConfigurationIsChecked) {
  ZmpLagAdaptationConfig c;
  EXPECT_TRUE(c.valid());
  for (auto bad : {+[](ZmpLagAdaptationConfig& x) { x.design_ratio_x = 0.0; },
                   +[](ZmpLagAdaptationConfig& x) { x.design_ratio_y = -1.0; },
                   +[](ZmpLagAdaptationConfig& x) { x.min_lag_s = -0.1; },
                   +[](ZmpLagAdaptationConfig& x) { x.max_lag_s = 0.01; },  // below min_lag_s
                   +[](ZmpLagAdaptationConfig& x) { x.max_log_rate_per_s = std::nan(""); }}) {
    ZmpLagAdaptationConfig b;
    bad(b);
    EXPECT_FALSE(b.valid());
  }
}

// Closed on a first-order ZMP whose lag the loop itself lengthens (a stand-in for the walk:
// measured lag = 0.015 s + 0.03 x design T_p, the slope the zmp_lag_sweep campaign shows
// in y), estimator and law settle at the fixed point T = 10 (0.015 + 0.03 T), T = 0.214 s,
// from both wrong starts (20 s: near the fixed point the estimate, 1 s of memory, leads).
TEST(ZmpLagAdaptation, EstimatorAndLawSettleAtTheFixedPointFromBothStarts) {
  ZmpLagAdaptationConfig c;
  c.enabled = true;
  c.design_ratio_x = 10.0;
  const double fixed_point = 10.0 * 0.015 / (1.0 - 10.0 * 0.03);
  for (const double start : {0.0275, 1.0}) {
    ZmpLagEstimatorConfig ec = config();
    ec.initial_lag_s = start;
    ZmpLagEstimator est;
    ASSERT_TRUE(est.configure(ec));
    FirstOrderZmp plant{0.015 + 0.03 * start};
    double tp = start;
    for (int k = 0; k < 4000; ++k) {  // 20 s
      const double u = command(k);
      est.update(plant.p, u, true);
      plant.step(u);
      tp = adaptZmpLag(c, 0, tp, est.lag_s(), est.confident(), kDt);
      plant.lag_s = 0.015 + 0.03 * tp;
    }
    EXPECT_NEAR(tp, fixed_point, 0.02 * fixed_point) << "start " << start;
  }
}

}  // namespace
}  // namespace softwalk
