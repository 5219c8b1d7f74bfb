#include "softwalk/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace softwalk {

const char* toString(ControllerState state) {
  switch (state) {
    case ControllerState::Init: return "init";
    case ControllerState::HalfSitting: return "half_sitting";
    case ControllerState::Standing: return "standing";
    case ControllerState::Stopped: return "stopped";
  }
  return "unknown";
}

Eigen::VectorXd halfSittingPosture(const KinematicModel& model, const RobotDescription& robot) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.numJoints());
  for (const auto& [name, angle] : robot.half_sitting) {
    const int j = model.jointIndex(name);
    if (j < 0) {
      throw std::invalid_argument("half_sitting_deg: joint '" + name + "' is not in the URDF " +
                                  robot.urdf_path);
    }
    if (angle < model.jointLower()(j) || angle > model.jointUpper()(j)) {
      throw std::invalid_argument("half_sitting_deg: joint '" + name + "' angle " +
                                  std::to_string(angle) + " rad is outside its limits [" +
                                  std::to_string(model.jointLower()(j)) + ", " +
                                  std::to_string(model.jointUpper()(j)) + "]");
    }
    q(j) = angle;
  }
  return q;
}

void Controller::init(const KinematicModel& model, const RobotDescription& robot,
                      const ControllerConfig& config) {
  if (!(config.control_period_s > 0.0)) {
    throw std::invalid_argument("controller: control_period_s must be positive");
  }
  for (const auto& leg : robot.leg_joints) {
    for (const auto& name : leg) {
      if (model.jointIndex(name) < 0) {
        throw std::invalid_argument("leg joint '" + name + "' is not in the URDF " +
                                    robot.urdf_path);
      }
    }
  }
  config_ = config;
  q_half_sitting_ = halfSittingPosture(model, robot);
  q_start_ = q_half_sitting_;
  q_target_ = q_half_sitting_;
  state_ = ControllerState::Init;
  tick_ = 0;
  phase_time_s_ = 0.0;
}

void Controller::update(const hal::RobotState& state, hal::JointCommand& command) {
  const double dt = config_.control_period_s;
  switch (state_) {
    case ControllerState::Init:
      // Start the ramp from where the robot is, joint by joint; a joint without a valid
      // reading starts at its half-sitting angle.
      for (Eigen::Index j = 0; j < q_start_.size(); ++j) {
        const bool ok = j < state.joint_valid.size() && state.joint_valid(j) &&
                        std::isfinite(state.joint_position(j));
        q_start_(j) = ok ? state.joint_position(j) : q_half_sitting_(j);
      }
      phase_time_s_ = 0.0;
      state_ = ControllerState::HalfSitting;
      [[fallthrough]];
    case ControllerState::HalfSitting: {
      phase_time_s_ += dt;
      const double T = config_.posture_transition_s;
      const double s = T > 0.0 ? std::clamp(phase_time_s_ / T, 0.0, 1.0) : 1.0;
      // Minimum-jerk blend: zero velocity and acceleration at both ends.
      const double blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
      q_target_ = q_start_ + blend * (q_half_sitting_ - q_start_);
      if (s >= 1.0) state_ = ControllerState::Standing;
      break;
    }
    case ControllerState::Standing:
      q_target_ = q_half_sitting_;
      break;
    case ControllerState::Stopped:
      break;
  }
  command.stamp_ns = state.stamp_ns;
  command.mode = hal::ServoMode::Position;
  command.position = q_target_;
  command.velocity_ff.setZero();
  command.torque_ff.setZero();
  ++tick_;
}

}  // namespace softwalk
