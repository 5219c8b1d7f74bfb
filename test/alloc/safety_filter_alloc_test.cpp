// The safety filter's read() and write() allocate nothing, around the MuJoCo HAL driven by
// the walking controller (10,000 ticks of HRP-4 standing and walking), then in every safe
// state. The walk itself must not trip the filter with its default configuration.
#include "alloc_counter.hpp"
#include "sim_rig.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace softwalk::test {
namespace {

constexpr int kTicks = 10000;

TEST(Allocations, SafetyFilterAroundMujocoWalking) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.controller.walk.parameters.num_steps = 18;
  rig.scenario.controller.walk.parameters.ssp_duration_s = 1.0;
  rig.scenario.controller.walk.parameters.dsp_duration_s = 0.5;
  // The filter's own cost: around a backend that allocates nothing in read() and write()
  // (rigid soles, no sensor noise).
  rig.scenario.world.sole = sim::SoleKind::RigidFootBox;
  rig.scenario.sensor_noise = sim::SensorNoiseOptions{};
  ASSERT_TRUE(rig.start()) << rig.error;
  hal::SafetyFilter& filter = rig.loop.filter();

  std::size_t allocations = 0;
  int walking_ticks = 0;
  for (int k = 0; k < kTicks; ++k) {
    {
      CountAllocations scope;
      ASSERT_EQ(rig.loop.read(), hal::HalStatus::Ok) << filter.lastError();
      allocations += scope.count();
    }
    rig.loop.update();
    if (rig.controller().state() == ControllerState::Walking) ++walking_ticks;
    {
      CountAllocations scope;
      bool serviced = true;
      ASSERT_NE(rig.loop.write(serviced), hal::HalStatus::Error) << filter.lastError();
      allocations += scope.count();
    }
    ASSERT_FALSE(filter.faulted()) << "tick " << k << ": " << filter.lastError();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(walking_ticks, kTicks / 2);
  EXPECT_EQ(filter.status().event_count, 0);

  // Trip, escalate, clear: the safe paths allocate nothing either.
  hal::RobotState state = rig.loop.state();
  hal::JointCommand command = rig.loop.command();
  hal::JointCommand applied = rig.loop.applied();
  command.position[0] = std::numeric_limits<double>::quiet_NaN();
  CountAllocations scope;
  for (int k = 0; k < 200; ++k) {
    ASSERT_NE(filter.read(state), hal::HalStatus::Error);
    ASSERT_NE(filter.write(command, applied), hal::HalStatus::Error);
    if (k == 100) filter.requestSafeState(hal::SafeLevel::ZeroTorqueDamping);
    if (k == 150) filter.clearFault();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_NE(filter.level(), hal::SafeLevel::Normal);
}

}  // namespace
}  // namespace softwalk::test
