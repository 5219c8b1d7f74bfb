// The paper's layers and their chain allocate nothing in their update: 10,000 each.
#include "alloc_counter.hpp"

#include "softwalk/stabilizer.hpp"
#include "softwalk/zmp_lag_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace softwalk::test {
namespace {

constexpr int kUpdates = 10000;

StabilizerInput inputAt(int k) {
  StabilizerInput in;
  const double s = std::sin(0.01 * k), c = std::cos(0.013 * k);
  in.phase = static_cast<StancePhase>(k % 3);
  in.feet[0] = {Eigen::Vector2d(100.0, 0.09), 0.0};
  in.feet[1] = {Eigen::Vector2d(100.0, -0.09), 0.1};
  in.desired.com_pos_world = Eigen::Vector2d(100.0 + 0.02 * s, 0.05 * c);
  in.desired.zmp_pos_world = Eigen::Vector2d(100.0 + 0.03 * c, 0.08 * s);
  in.measured = in.desired;
  in.measured.com_pos_world.x() += 0.01 * c;
  in.com_pos_world << in.measured.com_pos_world, 0.78;
  for (auto& mu : in.mu_measured_sole) mu << 0.0, 0.0, 180.0 + 20.0 * s, 0.01 * c, 0.01 * s, 0.0;
  return in;
}

TEST(Allocations, ZmpComTracking) {
  ZmpComTracker tracker;
  tracker.init(ZmpComTrackingConfig{});
  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) {
    const StabilizerInput in = inputAt(k);
    tracker.update(in.desired, in.measured);
    if (k == kUpdates / 2) {  // run-time changes are allocation-free too
      tracker.setZmpLag(0.08);
      tracker.setWindow(0.3);
      tracker.setPoles(paperZmpComPoles(0.75));
    }
  }
  EXPECT_EQ(scope.count(), 0u);
}

TEST(Allocations, ForceDistribution) {
  ForceDistributor distributor(ForceDistributionConfig{});
  double sink = 0.0;
  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) {
    const StabilizerInput in = inputAt(k);
    DistributionInput d;
    d.phase = in.phase;
    d.feet = in.feet;
    d.zmp_control_world = in.desired.zmp_pos_world;
    d.com_pos_world = in.com_pos_world;
    d.omega_sq = 9.81 / 0.78;
    d.mass_kg = 38.0;
    sink += distributor.distribute(d).force_world.z();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GT(sink, 0.0);
}

TEST(Allocations, SoleAdmittance) {
  SoleAdmittance admittance;
  admittance.init(SoleAdmittanceConfig{});
  SoleWrench6d ref;
  ref << 0.0, 0.0, 190.0, 0.0, 0.0, 0.0;
  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) {
    const auto phase = static_cast<SoleContactPhase>(k % 3);
    admittance.update(phase, ref, inputAt(k).mu_measured_sole[0]);
  }
  EXPECT_EQ(scope.count(), 0u);
}

TEST(Allocations, StabilizerChain) {
  Stabilizer stabilizer;
  stabilizer.init(StabilizerConfig{});
  StabilizerOutput out;
  StabilizerTelemetry tel;
  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) stabilizer.update(inputAt(k), out, tel);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(out.offset_sole[0].allFinite());
}

TEST(Allocations, ZmpLagEstimator) {
  ZmpLagEstimator est;
  ASSERT_TRUE(est.configure(ZmpLagEstimatorConfig{}));
  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) {
    const StabilizerInput in = inputAt(k);
    est.update(in.measured.zmp_pos_world.y() + 0.01 * std::sin(0.05 * k), in.desired.zmp_pos_world.y(), k % 97 != 0);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(est.lag_s()));
}

}  // namespace
}  // namespace softwalk::test
