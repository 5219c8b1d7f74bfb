// The SocketCAN HAL as a backend of the robot runner: the real servos on the control PC's
// CAN interfaces (hal/can/PROTOCOL.md, config/robots/<robot>/can_bus.yaml).
#pragma once

#include "yaml_reader.hpp"

#include "softwalk/config.hpp"
#include "softwalk/hal/robot_hal.hpp"

#include <memory>

namespace softwalk::robot {

/// Reads the backend's keys (`bus_map`: a bus map YAML relative to the runner config,
/// default the robot's can_bus.yaml) and builds the HAL with each servo's gains and the
/// URDF's limits. The interfaces are opened at configure().
std::unique_ptr<hal::RobotHal> makeCanHal(config::YamlReader& options, const Scenario& scenario);

}  // namespace softwalk::robot
