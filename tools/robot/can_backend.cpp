#include "can_backend.hpp"

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace softwalk::robot {

std::unique_ptr<hal::RobotHal> makeCanHal(config::YamlReader& options, const Scenario& scenario) {
  const std::string given = options.getString("bus_map", "");
  const std::string path =
      given.empty() ? scenario.can.bus_map_path : config::resolvePath(config::directoryOf(options.file()), given);
  if (!config::fileExists(path))
    options.fail("bus_map", "an existing bus map YAML (relative to this file)", "\"" + path + "\"");
  options.finish();
  hal::can::CanHalOptions o;
  o.map = hal::can::loadBusMap(path);
  const KinematicModel model = KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link);
  for (int i = 0; i < model.numJoints(); ++i) {
    const std::string& name = model.jointNames()[static_cast<size_t>(i)];
    const ServoModel& servo = scenario.robot.servoFor(name);
    hal::can::ServoSettings s;
    s.kp_Nm_per_rad = servo.kp_Nm_per_rad;
    s.kd_Nms_per_rad = servo.kd_Nms_per_rad;
    s.hold_kd_Nms_per_rad = servo.kd_Nms_per_rad;
    s.torque_limit_Nm = std::isfinite(model.jointEffortLimit()[i]) ? model.jointEffortLimit()[i] : 327.67;
    s.position_min_rad = std::max(-7.0, model.jointLower()[i]);
    s.position_max_rad = std::min(7.0, model.jointUpper()[i]);
    s.velocity_limit_radps = std::isfinite(model.jointVelocityLimit()[i]) ? model.jointVelocityLimit()[i] : 50.0;
    o.servos.emplace_back(name, s);
  }
  return std::make_unique<hal::can::CanHal>(std::move(o));
}

}  // namespace softwalk::robot
