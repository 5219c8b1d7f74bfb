// The runner's backends, chosen by the config's `hal.kind`.
#pragma once

#include "runner_config.hpp"

#include "softwalk/run/backend.hpp"

#include <memory>

namespace softwalk::robot {

/// The backend named by config.kind, built from the scenario (robot, timing, world) and
/// the backend's own keys in the `hal:` mapping (config.options). Not yet brought up: the
/// runner's ControlLoop wraps it in the SafetyFilter and drives its lifecycle. Throws
/// ConfigError ("<file>:<line>: hal.<key>: expected ...") for a bad backend key or a kind
/// that this build does not contain.
std::unique_ptr<run::Backend> makeBackend(const HalConfig& config, const sim::SimScenario& scenario,
                                          const KinematicModel& model);

}  // namespace softwalk::robot
