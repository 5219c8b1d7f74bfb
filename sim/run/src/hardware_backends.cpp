#include "softwalk/run/hardware_backends.hpp"

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/hal/lcm_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <cctype>

namespace softwalk::run {

std::unique_ptr<Backend> makeCanBackend(config::YamlReader& options, const sim::SimScenario& scenario) {
  const std::string given = options.getString("bus_map", "");
  const std::string path =
      given.empty() ? scenario.can.bus_map_path : config::resolvePath(config::directoryOf(options.file()), given);
  if (!config::fileExists(path))
    options.fail("bus_map", "an existing bus map YAML (relative to this file)", "\"" + path + "\"");
  options.finish();
  hal::can::CanHalOptions o;
  o.map = hal::can::loadBusMap(path);
  const KinematicModel model = KinematicModel::fromRobot(scenario.robot);
  o.servos = hal::can::servoSettings(model, scenario.robot);
  return std::make_unique<HalBackend>("can", std::make_unique<hal::can::CanHal>(std::move(o)));
}

std::unique_ptr<Backend> makeLcmBackend(config::YamlReader& options) {
  hal::LcmHalOptions o;
  o.lcm_url = options.getString("url");
  if (o.lcm_url.find("://") == std::string::npos)
    options.fail("url", "an LCM URL such as tcpq://127.0.0.1:7700", "\"" + o.lcm_url + "\"");
  o.channel_prefix = options.getString("channel_prefix", "SOFTWALK_HAL");
  for (char c : o.channel_prefix)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
      options.fail("channel_prefix", "letters, digits and '_' only", "\"" + o.channel_prefix + "\"");
  o.stale_ticks = options.getInt("stale_ticks", 2, 1, 100);
  o.echo_lag_tolerance = options.getInt("echo_lag_tolerance", 2, 0, 100);
  o.handshake_timeout_s = options.getDouble("handshake_timeout_s", 2.0, 0.01, 60.0);
  options.finish();
  return std::make_unique<HalBackend>("lcm", std::make_unique<hal::LcmHal>(std::move(o)));
}

}  // namespace softwalk::run
