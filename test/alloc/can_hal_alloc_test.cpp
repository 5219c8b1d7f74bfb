// The CAN HAL's read() and write() allocate nothing in steady state: 30 joints on 4 buses
// over socketpairs to the emulated servos (the emulator's own work is not counted).
#include "alloc_counter.hpp"
#include "servo_emulator.hpp"
#include "softwalk/config.hpp"
#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

namespace softwalk {
namespace {

TEST(CanHalAllocations, ReadAndWriteAllocateNothing) {
  const Scenario scenario = loadScenario(SOFTWALK_CONFIG_DIR "/scenarios/standing.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link);
  hal::MujocoHalOptions mo;
  mo.robot = scenario.robot;
  mo.world.timestep_s = scenario.timing.physics_step_s;
  hal::MujocoHal sim(mo);
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left, scenario.robot.ft_sensor_frames.right};
  desc.imu_frame = scenario.robot.imu_frame;
  desc.control_period_s = scenario.timing.control_period_s;
  ASSERT_EQ(sim.init(desc), hal::HalStatus::Ok);
  ASSERT_EQ(sim.configure(), hal::HalStatus::Ok);
  ASSERT_EQ(sim.activate(), hal::HalStatus::Ok);
  const hal::can::BusMap map = hal::can::loadBusMap(scenario.can.bus_map_path);
  sim::ServoEmulatorOptions eo;
  eo.map = map;
  eo.robot = scenario.robot;
  sim::ServoEmulator emulator(sim, eo);
  std::vector<hal::can::FrameLink> host(map.buses.size()), device(map.buses.size());
  std::string error;
  for (size_t b = 0; b < map.buses.size(); ++b) ASSERT_TRUE(hal::can::makeFramePair(host[b], device[b], "bus", error));
  ASSERT_TRUE(emulator.start(desc, std::move(device), error)) << error;
  hal::can::CanHalOptions co;
  co.map = map;
  co.servos = hal::can::servoSettings(model, scenario.robot);
  co.clock = &sim.clock();
  co.wait_hook = [&emulator] { emulator.service(); };
  hal::can::CanHal can_hal(co);
  can_hal.useLinks(std::move(host));
  ASSERT_EQ(can_hal.init(desc), hal::HalStatus::Ok) << can_hal.lastError();
  ASSERT_EQ(can_hal.configure(), hal::HalStatus::Ok) << can_hal.lastError();
  ASSERT_EQ(can_hal.activate(), hal::HalStatus::Ok) << can_hal.lastError();
  hal::RobotState state;
  state.resize(model.numJoints(), 2);
  hal::JointCommand command, applied;
  command.resize(model.numJoints());
  applied.resize(model.numJoints());
  ASSERT_EQ(can_hal.read(state), hal::HalStatus::Ok);
  command.position = state.joint_position;

  std::size_t allocations = 0;
  for (int k = 0; k < 2000; ++k) {
    {
      test::CountAllocations count;
      ASSERT_EQ(can_hal.write(command, applied), hal::HalStatus::Ok);
      allocations += count.count();
    }
    ASSERT_TRUE(emulator.tick());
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
