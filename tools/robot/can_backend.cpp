#include "can_backend.hpp"

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/kinematics.hpp"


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
  o.servos = hal::can::servoSettings(model, scenario.robot);
  return std::make_unique<hal::can::CanHal>(std::move(o));
}

}  // namespace softwalk::robot
