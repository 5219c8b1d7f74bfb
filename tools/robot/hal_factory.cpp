#include "hal_factory.hpp"

#include "can_backend.hpp"
#include "mujoco_backend.hpp"

namespace softwalk::robot {

namespace {

[[noreturn]] void notBuiltIn(config::YamlReader& options, HalKind kind) {
  options.fail("kind", "a HAL built into this softwalk-robot (mujoco, can)",
               std::string("\"") + toString(kind) + "\" (that backend is not built in yet)");
}

}  // namespace

std::unique_ptr<hal::RobotHal> makeHal(const HalConfig& config, const Scenario& scenario) {
  config::YamlReader options = config.options;  // each backend reads its keys, then finish()
  switch (config.kind) {
    case HalKind::Mujoco: return makeMujocoHal(options, scenario);
    // One case per backend: read its keys from `options`, return its RobotHal.
    case HalKind::Lcm: notBuiltIn(options, config.kind);
    case HalKind::Can: return makeCanHal(options, scenario);
  }
  notBuiltIn(options, config.kind);
}

}  // namespace softwalk::robot
