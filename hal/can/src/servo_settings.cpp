#include "softwalk/hal/can/servo_settings.hpp"

#include <algorithm>
#include <cmath>

namespace softwalk::hal::can {

std::vector<std::pair<std::string, ServoSettings>> servoSettings(const KinematicModel& model,
                                                                 const RobotDescription& robot) {
  std::vector<std::pair<std::string, ServoSettings>> out;
  for (int i = 0; i < model.numJoints(); ++i) {
    const std::string& name = model.jointNames()[static_cast<size_t>(i)];
    const ServoModel& servo = robot.servoFor(name);
    ServoSettings s;
    s.kp_Nm_per_rad = servo.kp_Nm_per_rad;
    s.kd_Nms_per_rad = servo.kd_Nms_per_rad;
    s.hold_kd_Nms_per_rad = servo.kd_Nms_per_rad;
    // Unlimited URDF values take the protocol's largest (the servo clamps to its rating).
    s.torque_limit_Nm = std::isfinite(model.jointEffortLimit()[i]) ? model.jointEffortLimit()[i] : 327.67;
    s.position_min_rad = std::max(-7.0, model.jointLower()[i]);
    s.position_max_rad = std::min(7.0, model.jointUpper()[i]);
    s.velocity_limit_radps = std::isfinite(model.jointVelocityLimit()[i]) ? model.jointVelocityLimit()[i] : 50.0;
    out.emplace_back(name, s);
  }
  return out;
}

}  // namespace softwalk::hal::can
