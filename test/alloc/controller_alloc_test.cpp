// The controller's tick allocates nothing once initialised: the full pipeline (estimator,
// WPG, stabilizer, whole-body kinematics, safety) for 10,000 ticks of HRP-4 standing and
// walking in MuJoCo. Only the controller's update is counted, not the simulator.
#include "alloc_counter.hpp"
#include "sim_rig.hpp"

#include <gtest/gtest.h>

namespace softwalk::test {
namespace {

constexpr int kTicks = 10000;

// kTicks ticks of the running rig, counting what the controller's update allocates.
void countTickAllocations(SimRig& rig, std::size_t& allocations) {
  for (int k = 0; k < kTicks; ++k) {
    ASSERT_EQ(rig.loop.read(), hal::HalStatus::Ok) << rig.loop.hal().lastError();
    {
      CountAllocations scope;
      rig.loop.update();
      allocations += scope.count();
    }
    bool serviced = true;
    ASSERT_NE(rig.loop.write(serviced), hal::HalStatus::Error) << rig.loop.hal().lastError();
  }
}

TEST(Allocations, ControllerTickStandingAndWalking) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.controller.walk.parameters.num_steps = 18;  // walking for most of the 50 s
  rig.scenario.controller.walk.parameters.ssp_duration_s = 1.0;
  rig.scenario.controller.walk.parameters.dsp_duration_s = 0.5;
  ASSERT_TRUE(rig.start()) << rig.error;

  std::size_t allocations = 0;
  int walking_ticks = 0;
  for (int k = 0; k < kTicks; ++k) {
    ASSERT_EQ(rig.loop.read(), hal::HalStatus::Ok) << rig.loop.hal().lastError();
    {
      CountAllocations scope;
      rig.loop.update();
      allocations += scope.count();
    }
    if (rig.controller().state() == ControllerState::Walking) ++walking_ticks;
    bool serviced = true;
    ASSERT_NE(rig.loop.write(serviced), hal::HalStatus::Error) << rig.loop.hal().lastError();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(walking_ticks, kTicks / 2) << "the count must cover walking, not only standing";
  EXPECT_NE(rig.controller().state(), ControllerState::Failsafe);
}

// Step adjustment, early touch-down and the whole-hull distribution in the tick: a sole
// shrunk for the DCM test by 6 cm (on HRP-4's 13 cm wide sole) makes every swing's DCM
// "off the sole", so landings move, swings re-target and the walk is re-planned tick after
// tick, all without allocating.
TEST(Allocations, ControllerTickWithStepAdjustment) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.controller.walk.parameters.num_steps = 8;
  rig.scenario.controller.step_adjustment.enabled = true;
  rig.scenario.controller.step_adjustment.ankle_margin_m = 0.06;
  rig.scenario.controller.step_adjustment.resync_com = true;
  rig.scenario.controller.step_adjustment.resync_min_shift_m = 0.0;
  rig.scenario.controller.stabilizer.distribution.whole_hull = true;
  ASSERT_TRUE(rig.start()) << rig.error;

  std::size_t allocations = 0;
  ASSERT_NO_FATAL_FAILURE(countTickAllocations(rig, allocations));
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(rig.controller().telemetry().steps_adjusted, 0) << "the count must cover adjusted steps";
}

// Online T_p: the estimate and the gains recomputed every tick (bumpless), from a wrong
// start so that the gains do move.
TEST(Allocations, ControllerTickWithZmpLagAdaptation) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.controller.walk.parameters.num_steps = 8;
  rig.scenario.controller.stabilizer.zmp_com.zmp_lag_s = 0.0275;
  rig.scenario.controller.zmp_lag_adaptation.enabled = true;
  ASSERT_TRUE(rig.start()) << rig.error;

  std::size_t allocations = 0;
  ASSERT_NO_FATAL_FAILURE(countTickAllocations(rig, allocations));
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(rig.controller().telemetry().zmp_lag_design_s.minCoeff(), 0.1) << "the gains must have moved";
}

}  // namespace
}  // namespace softwalk::test
