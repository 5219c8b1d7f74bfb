#include "softwalk/run/backend.hpp"

#include <algorithm>

namespace softwalk::run {

hal::HalDescription halDescription(const KinematicModel& model, const Scenario& scenario) {
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left, scenario.robot.ft_sensor_frames.right};
  desc.imu_frame = scenario.robot.imu_frame;
  desc.control_period_s = scenario.timing.control_period_s;
  return desc;
}

Eigen::Isometry3d baseOnGround(const KinematicModel& model, const RobotDescription& robot,
                               const Eigen::VectorXd& q) {
  KinematicData data(model);
  forwardKinematics(model, data, Eigen::Isometry3d::Identity(), q);
  const Eigen::Vector3d left = framePose(data, model.frameIndex(robot.sole_frames.left)).translation();
  const Eigen::Vector3d right = framePose(data, model.frameIndex(robot.sole_frames.right)).translation();
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d mid = 0.5 * (left + right);
  base.translation() = Eigen::Vector3d(-mid.x(), -mid.y(), -std::min(left.z(), right.z()));
  return base;
}

}  // namespace softwalk::run
