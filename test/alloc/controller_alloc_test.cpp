// The controller's tick allocates nothing once initialised: the full pipeline (estimator,
// WPG, stabilizer, whole-body kinematics, safety) for 10,000 ticks of HRP-4 standing and
// walking in MuJoCo. Only the controller's update is counted, not the simulator.
#include "alloc_counter.hpp"
#include "sim_rig.hpp"

#include <gtest/gtest.h>

namespace softwalk::test {
namespace {

constexpr int kTicks = 10000;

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

}  // namespace
}  // namespace softwalk::test
