// The CAN HAL's read() and write() allocate nothing in steady state: 30 joints on 4 buses
// over socketpairs to the emulated servos (the emulator's own work is not counted).
#include "alloc_counter.hpp"
#include "sim_rig.hpp"

#include <gtest/gtest.h>

namespace softwalk {
namespace {

TEST(CanHalAllocations, ReadAndWriteAllocateNothing) {
  test::SimRig rig("scenarios/standing.yaml");
  ASSERT_TRUE(rig.start("can")) << rig.error;
  hal::RobotHal& can_hal = rig.backend->hal();  // the CAN HAL itself, without the filter
  hal::RobotState state = rig.loop.state();
  hal::JointCommand command = rig.loop.command();
  hal::JointCommand applied = rig.loop.applied();
  ASSERT_EQ(can_hal.read(state), hal::HalStatus::Ok);
  command.position = state.joint_position;

  std::size_t allocations = 0;
  for (int k = 0; k < 2000; ++k) {
    {
      test::CountAllocations count;
      ASSERT_EQ(can_hal.write(command, applied), hal::HalStatus::Ok);
      allocations += count.count();
    }
    ASSERT_TRUE(rig.backend->afterWrite()) << rig.backend->lastError();  // the emulated servos
    {
      test::CountAllocations count;
      ASSERT_EQ(can_hal.read(state), hal::HalStatus::Ok);
      allocations += count.count();
    }
    ASSERT_TRUE(state.joint_valid.all());
  }
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace softwalk
