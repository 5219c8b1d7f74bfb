// The LCM HAL as a backend of the robot runner: the controller's side of a bridge process
// that owns the hardware (hal/lcm/README.md), or the simulator (softwalk-sim --bridge URL).
#pragma once

#include "yaml_reader.hpp"

#include "softwalk/config.hpp"
#include "softwalk/hal/robot_hal.hpp"

#include <memory>

namespace softwalk::robot {

/// Reads the backend's keys: `url` (required, e.g. tcpq://127.0.0.1:7700), `channel_prefix`
/// (SOFTWALK_HAL), `stale_ticks` (2), `echo_lag_tolerance` (2), `handshake_timeout_s` (2).
std::unique_ptr<hal::RobotHal> makeLcmHal(config::YamlReader& options, const Scenario& scenario);

}  // namespace softwalk::robot
