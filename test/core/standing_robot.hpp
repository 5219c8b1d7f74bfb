// A controller test's robot without a simulator: HRP-4 of paper_flat, and the sensor state
// of that robot standing still (upright, half its weight on each foot) in a given posture.
#pragma once

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/sim/scenario.hpp"

#include <string>

namespace softwalk::test {

struct StandingRobot {
  Scenario scenario = sim::loadSimScenario(std::string(SOFTWALK_CONFIG_DIR) + "/scenarios/paper_flat.yaml");
  KinematicModel model = KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link);
  hal::RobotState state;
  hal::JointCommand command;

  StandingRobot() {
    state.resize(model.numJoints(), 2);
    command.resize(model.numJoints());
  }
  /// `state` of a robot standing still in posture q, upright, half its weight on each foot.
  void standStill(const Eigen::VectorXd& q, int64_t stamp_ns) {
    state.stamp_ns = stamp_ns;
    state.joint_position = q;
    state.joint_velocity.setZero();
    state.joint_valid.setConstant(true);
    state.joint_stamp_ns.setConstant(stamp_ns);
    for (auto& ft : state.force_torque) {
      ft.force_sensor = Eigen::Vector3d(0.0, 0.0, 0.5 * model.totalMass() * 9.81);
      ft.torque_sensor.setZero();
      ft.valid = true;
      ft.stamp_ns = stamp_ns;
    }
    state.imu.orientation_world_imu = Eigen::Quaterniond::Identity();
    state.imu.linear_acceleration_imu = Eigen::Vector3d(0.0, 0.0, 9.81);
    state.imu.valid = true;
    state.imu.stamp_ns = stamp_ns;
  }
};

}  // namespace softwalk::test
