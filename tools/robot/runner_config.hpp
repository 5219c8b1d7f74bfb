// The robot runner's configuration file (config/runner/README.md documents every key).
//
// Read once at start with the scenario loader's validating YAML reader: a missing file,
// malformed YAML, an unknown key, a wrong type or an out-of-range value throws a
// softwalk::ConfigError whose message is one line, "<file>:<line>: <key>: expected ...".
#pragma once

#include "softwalk/sim/scenario.hpp"
#include "softwalk/yaml_reader.hpp"

#include <string>

namespace softwalk::robot {

/// Which backend the runner drives. The names are the config's `hal.kind` values.
enum class HalKind { Mujoco, Lcm, Can };
const char* toString(HalKind kind);

/// The `hal:` mapping. `kind` is read by the runner config; every other key belongs to the
/// backend, which reads it from `options` in makeHal() (hal_factory.hpp) and rejects the
/// keys it does not know, with the file and line.
struct HalConfig {
  HalKind kind = HalKind::Mujoco;
  config::YamlReader options{YAML::Node(YAML::NodeType::Map), "", "hal"};  ///< `kind` consumed
};

/// The `realtime:` mapping. Each step is off at its neutral value.
struct RealtimeConfig {
  bool lock_memory = false;  ///< mlockall + stack prefault
  int fifo_priority = 0;     ///< SCHED_FIFO priority, 0: leave the scheduler alone
  int cpu = -1;              ///< pin to this CPU, -1: leave the affinity alone
  /// true: a failed step stops the runner (exit 2, its message); false: a warning.
  bool required = false;
};

/// The `safety:` mapping: the safety filter's freshness tolerances (its other limits come
/// from the URDF; docs/safety.md). Defaults are the filter's.
struct SafetyConfig {
  int joint_stale_ticks = 3;
  int state_stale_ticks = 3;
  double max_stamp_gap_periods = 3.0;
  int servo_fault_ticks = 40;
};

/// The `telemetry:` mapping: the same channels as softwalk-sim's log, handed to a publisher
/// thread (the tick only copies into a ring).
struct TelemetryConfig {
  std::string lcm_url;  ///< live, e.g. udpm://239.255.76.67:7667?ttl=0; empty: none
  std::string log;      ///< an LCM log file written by its own thread; empty: none
};

/// The `pacing:` mapping: what releases a tick.
enum class PacingMode {
  FreeRunning,     ///< the runner's own clock, every control period (absolute release times)
  StateTriggered,  ///< the arrival of the robot's next state (hal.kind lcm)
};
const char* toString(PacingMode mode);

struct PacingConfig {
  PacingMode mode = PacingMode::FreeRunning;
  /// StateTriggered: after a state, how long to wait for the next before the tick runs on
  /// the last one (a missed state) [control periods]; after a miss, one period more each.
  double state_deadline_periods = 1.5;
};

struct RunnerConfig {
  std::string path;           ///< the file it was loaded from
  sim::SimScenario scenario;  ///< robot, controller, walk, timing and world (scenario: key)
  HalConfig hal;
  PacingConfig pacing;
  RealtimeConfig realtime;
  SafetyConfig safety;
  TelemetryConfig telemetry;
  double duration_s = 0.0;    ///< 0: until SIGINT or SIGTERM
  int hold_ticks = 200;       ///< ticks of commanded safe state after a stop, before deactivate
  double progress_period_s = 5.0;  ///< a progress line on stderr this often, 0: none
};

/// Throws ConfigError.
RunnerConfig loadRunnerConfig(const std::string& path);

}  // namespace softwalk::robot
