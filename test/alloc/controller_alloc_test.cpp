// The controller's tick allocates nothing once initialised: the full pipeline (estimator,
// WPG, stabilizer, whole-body kinematics, safety) for 10,000 ticks of HRP-4 standing and
// walking in MuJoCo. Only controller.update() is counted, not the simulator.
#include "alloc_counter.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

namespace softwalk::test {
namespace {

constexpr int kTicks = 10000;

TEST(Allocations, ControllerTickStandingAndWalking) {
  Scenario scenario = loadScenario(std::string(SOFTWALK_CONFIG_DIR) + "/scenarios/paper_flat.yaml");
  scenario.controller.walk.parameters.num_steps = 18;  // walking for most of the 50 s
  scenario.controller.walk.parameters.ssp_duration_s = 1.0;
  scenario.controller.walk.parameters.dsp_duration_s = 0.5;
  const KinematicModel model = KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link);
  Controller controller;
  controller.init(model, scenario.robot, scenario.controller);

  hal::MujocoHalOptions options;
  options.robot = scenario.robot;
  options.world.timestep_s = scenario.timing.physics_step_s;
  hal::MujocoHal hal(options);
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left, scenario.robot.ft_sensor_frames.right};
  desc.imu_frame = scenario.robot.imu_frame;
  desc.control_period_s = scenario.timing.control_period_s;
  ASSERT_EQ(hal.init(desc), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.configure(), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.setInitialStateOnGround(Eigen::Isometry3d::Identity(), controller.halfSitting()),
            hal::HalStatus::Ok)
      << hal.lastError();
  ASSERT_EQ(hal.activate(), hal::HalStatus::Ok) << hal.lastError();

  hal::RobotState state;
  state.resize(model.numJoints(), 2);
  hal::JointCommand command, applied;
  command.resize(model.numJoints());
  applied.resize(model.numJoints());

  std::size_t allocations = 0;
  int walking_ticks = 0;
  for (int k = 0; k < kTicks; ++k) {
    ASSERT_EQ(hal.read(state), hal::HalStatus::Ok);
    {
      CountAllocations scope;
      controller.update(state, command);
      allocations += scope.count();
    }
    if (controller.state() == ControllerState::Walking) ++walking_ticks;
    ASSERT_NE(hal.write(command, applied), hal::HalStatus::Error);
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(walking_ticks, kTicks / 2) << "the count must cover walking, not only standing";
  EXPECT_NE(controller.state(), ControllerState::Failsafe);
}

}  // namespace
}  // namespace softwalk::test
