// The real-time paths allocate nothing once initialised: 10,000 updates each.
#include "alloc_counter.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

namespace softwalk::test {
namespace {

constexpr int kUpdates = 10000;

struct Hrp4 {
  RobotDescription robot = loadRobotDescription(std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml");
  KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
};

TEST(Allocations, ControllerUpdate) {
  Hrp4 hrp4;
  Controller controller;
  ControllerConfig config;
  config.posture_transition_s = 1.0;
  controller.init(hrp4.model, hrp4.robot, config);
  hal::RobotState state;
  state.resize(hrp4.model.numJoints(), 2);
  state.joint_valid.setConstant(true);
  hal::JointCommand command;
  command.resize(hrp4.model.numJoints());

  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) {
    state.stamp_ns = k * 5'000'000LL;
    controller.update(state, command);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(controller.state(), ControllerState::Standing);  // the ramp ran to its end
}

TEST(Allocations, ForwardKinematicsAndJacobians) {
  Hrp4 hrp4;
  KinematicData data(hrp4.model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hrp4.model.numJoints());
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, hrp4.model.nv());
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jcom(3, hrp4.model.nv());
  const int sole = hrp4.model.frameIndex(hrp4.robot.sole_frames.left);
  ASSERT_GE(sole, 0);
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();

  CountAllocations scope;
  for (int k = 0; k < kUpdates; ++k) {
    q(k % q.size()) = 1e-4 * k;
    base.translation().x() = 1e-3 * k;
    forwardKinematics(hrp4.model, data, base, q);
    frameJacobian(hrp4.model, data, sole, J);
    comJacobian(hrp4.model, data, Jcom);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(J.allFinite());
}

}  // namespace
}  // namespace softwalk::test
