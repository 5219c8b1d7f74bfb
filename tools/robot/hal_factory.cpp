#include "hal_factory.hpp"

#include "can_backend.hpp"
#include "lcm_backend.hpp"
#include "mujoco_backend.hpp"

namespace softwalk::robot {

std::unique_ptr<hal::RobotHal> makeHal(const HalConfig& config, const Scenario& scenario) {
  config::YamlReader options = config.options;  // each backend reads its keys, then finish()
  switch (config.kind) {
    case HalKind::Mujoco: return makeMujocoHal(options, scenario);
    // One case per backend: read its keys from `options`, return its RobotHal.
    case HalKind::Lcm: return makeLcmHal(options, scenario);
    case HalKind::Can: return makeCanHal(options, scenario);
  }
  options.fail("kind", "mujoco, can or lcm", std::string("\"") + toString(config.kind) + "\"");
}

}  // namespace softwalk::robot
