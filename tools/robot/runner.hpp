// softwalk-robot's run: the controller on the configured backend in real time
// (config/runner/README.md), until SIGINT, SIGTERM or the configured duration; then the safe
// state for stop.hold_ticks ticks and deactivate.
#pragma once

#include "runner_config.hpp"

#include <string>

namespace softwalk::robot {

/// Runs `rc` (loaded from `config_path`, recorded in the log). Returns the exit code: 0 clean
/// stop, 1 failure (HAL error, safety trip, controller failsafe, the simulated robot fell),
/// 2 configuration error (including a required real-time step that is not permitted).
int runRobot(const RunnerConfig& rc, const std::string& config_path);

}  // namespace softwalk::robot
