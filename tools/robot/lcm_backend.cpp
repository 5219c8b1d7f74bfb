#include "lcm_backend.hpp"

#include "softwalk/hal/lcm_hal.hpp"

namespace softwalk::robot {

std::unique_ptr<hal::RobotHal> makeLcmHal(config::YamlReader& options, const Scenario& /*scenario*/) {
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
  return std::make_unique<hal::LcmHal>(std::move(o));
}

}  // namespace softwalk::robot
