// The robot's own HALs as run backends (softwalk-robot): nothing stands behind them but the
// servos, so prepare/afterWrite have nothing to do and there is no ground truth. Each reads
// its keys from the runner file's `hal:` mapping (config/runner/README.md) and rejects the
// others (ConfigError "<file>:<line>: hal.<key>: expected ...").
#pragma once

#include "softwalk/run/backend.hpp"
#include "softwalk/sim/scenario.hpp"
#include "softwalk/yaml_reader.hpp"

#include <memory>

namespace softwalk::run {

/// A backend that is only its HAL.
class HalBackend final : public Backend {
 public:
  HalBackend(const char* kind, std::unique_ptr<hal::RobotHal> hal) : kind_(kind), hal_(std::move(hal)) {}
  const char* kind() const override { return kind_; }
  hal::RobotHal& hal() override { return *hal_; }

 private:
  const char* kind_;
  std::unique_ptr<hal::RobotHal> hal_;
};

/// The SocketCAN HAL on the interfaces of the bus map: `bus_map` (relative to the runner
/// file; default: the scenario's, can_bus.yaml beside the robot YAML).
std::unique_ptr<Backend> makeCanBackend(config::YamlReader& options, const sim::SimScenario& scenario);

/// The LCM HAL to a bridge process: `url`, `channel_prefix`, `stale_ticks`,
/// `echo_lag_tolerance`, `handshake_timeout_s`.
std::unique_ptr<Backend> makeLcmBackend(config::YamlReader& options);

}  // namespace softwalk::run
