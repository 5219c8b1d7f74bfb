// The safety filter's read() and write() allocate nothing, around the MuJoCo HAL driven by
// the walking controller (10,000 ticks of HRP-4 standing and walking), then in every safe
// state. The walk itself must not trip the filter with its default configuration.
#include "alloc_counter.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/hal/safety_filter.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace softwalk::test {
namespace {

constexpr int kTicks = 10000;

TEST(Allocations, SafetyFilterAroundMujocoWalking) {
  Scenario scenario = loadScenario(std::string(SOFTWALK_CONFIG_DIR) + "/scenarios/paper_flat.yaml");
  scenario.controller.walk.parameters.num_steps = 18;
  scenario.controller.walk.parameters.ssp_duration_s = 1.0;
  scenario.controller.walk.parameters.dsp_duration_s = 0.5;
  const KinematicModel model = KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link);
  Controller controller;
  controller.init(model, scenario.robot, scenario.controller);

  hal::MujocoHalOptions options;
  options.robot = scenario.robot;
  options.world.timestep_s = scenario.timing.physics_step_s;
  hal::MujocoHal mujoco(options);
  hal::SafetyFilter hal(mujoco, hal::SafetyLimits::fromJointLimits(
                                    model.jointLower(), model.jointUpper(),
                                    model.jointVelocityLimit(), model.jointEffortLimit()));
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left, scenario.robot.ft_sensor_frames.right};
  desc.imu_frame = scenario.robot.imu_frame;
  desc.control_period_s = scenario.timing.control_period_s;
  ASSERT_EQ(hal.init(desc), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.configure(), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(mujoco.setInitialStateOnGround(Eigen::Isometry3d::Identity(), controller.halfSitting()),
            hal::HalStatus::Ok)
      << mujoco.lastError();
  ASSERT_EQ(hal.activate(), hal::HalStatus::Ok) << hal.lastError();

  hal::RobotState state;
  state.resize(model.numJoints(), 2);
  hal::JointCommand command, applied;
  command.resize(model.numJoints());
  applied.resize(model.numJoints());

  std::size_t allocations = 0;
  int walking_ticks = 0;
  for (int k = 0; k < kTicks; ++k) {
    {
      CountAllocations scope;
      ASSERT_EQ(hal.read(state), hal::HalStatus::Ok) << hal.lastError();
      allocations += scope.count();
    }
    controller.update(state, command);
    if (controller.state() == ControllerState::Walking) ++walking_ticks;
    {
      CountAllocations scope;
      ASSERT_NE(hal.write(command, applied), hal::HalStatus::Error) << hal.lastError();
      allocations += scope.count();
    }
    ASSERT_FALSE(hal.faulted()) << "tick " << k << ": " << hal.lastError();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(walking_ticks, kTicks / 2);
  EXPECT_EQ(hal.status().event_count, 0);

  // Trip, escalate, clear: the safe paths allocate nothing either.
  command.position[0] = std::numeric_limits<double>::quiet_NaN();
  CountAllocations scope;
  for (int k = 0; k < 200; ++k) {
    ASSERT_NE(hal.read(state), hal::HalStatus::Error);
    ASSERT_NE(hal.write(command, applied), hal::HalStatus::Error);
    if (k == 100) hal.requestSafeState(hal::SafeLevel::ZeroTorqueDamping);
    if (k == 150) hal.clearFault();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_NE(hal.level(), hal::SafeLevel::Normal);
}

}  // namespace
}  // namespace softwalk::test
