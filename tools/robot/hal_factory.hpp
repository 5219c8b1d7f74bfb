// The runner's HAL backends, chosen by the config's `hal.kind`.
#pragma once

#include "runner_config.hpp"

#include "softwalk/config.hpp"
#include "softwalk/hal/robot_hal.hpp"

#include <memory>

namespace softwalk::robot {

/// The backend named by config.kind, built from the scenario (robot, timing, world) and
/// the backend's own keys in the `hal:` mapping (config.options). Not yet initialised: the
/// runner wraps it in the SafetyFilter and drives its lifecycle. Throws ConfigError
/// ("<file>:<line>: hal.<key>: expected ...") for a bad backend key or a kind that this
/// build does not contain.
std::unique_ptr<hal::RobotHal> makeHal(const HalConfig& config, const Scenario& scenario);

}  // namespace softwalk::robot
