// The controller's top level: one fixed-step update per tick, from the HAL's RobotState
// to a JointCommand. States: Init -> HalfSitting (move from the posture found at start to
// half-sitting) -> Standing (hold it). Walking and the failsafe arrive with the walking
// pipeline (estimator, WPG, stabilizer, whole-body kinematics).
//
// init() builds everything and may throw; update() is real-time (no allocation, no
// exceptions, no I/O).
#pragma once

#include "softwalk/hal/types.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/robot_description.hpp"

#include <cstdint>

namespace softwalk {

enum class ControllerState : uint8_t { Init, HalfSitting, Standing, Stopped };
const char* toString(ControllerState state);

struct ControllerConfig {
  double control_period_s = 0.005;
  /// Time to move from the start posture to half-sitting [s]; 0 jumps (only sensible
  /// when the robot already is in half-sitting).
  double posture_transition_s = 1.0;
};

class Controller {
 public:
  /// Throws std::invalid_argument if the robot description names joints the model lacks.
  void init(const KinematicModel& model, const RobotDescription& robot,
            const ControllerConfig& config);

  /// One tick. The first call captures the measured posture as the start of the ramp.
  void update(const hal::RobotState& state, hal::JointCommand& command);

  /// Asks the controller to stop: it keeps holding its last posture target.
  void stop() { state_ = ControllerState::Stopped; }

  ControllerState state() const { return state_; }
  int64_t tick() const { return tick_; }
  /// Half-sitting in the model's joint order [rad].
  const Eigen::VectorXd& halfSitting() const { return q_half_sitting_; }

 private:
  ControllerConfig config_;
  ControllerState state_ = ControllerState::Init;
  int64_t tick_ = 0;
  double phase_time_s_ = 0.0;
  Eigen::VectorXd q_half_sitting_;
  Eigen::VectorXd q_start_;
  Eigen::VectorXd q_target_;
};

/// Half-sitting of `robot` as a joint vector in `model`'s order. Throws
/// std::invalid_argument naming a joint the model lacks or an angle beyond its limits.
Eigen::VectorXd halfSittingPosture(const KinematicModel& model, const RobotDescription& robot);

}  // namespace softwalk
