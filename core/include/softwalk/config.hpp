// Configuration loading. YAML is read once at init and validated: a missing file,
// malformed YAML, an unknown key, a wrong type or an out-of-range value throws a
// ConfigError whose message is one line naming the file, the key and what was expected.
// Executables print that line and exit with code 2.
#pragma once

#include "softwalk/robot_description.hpp"

#include <stdexcept>
#include <string>

namespace softwalk {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads a robot YAML (config/robots/<robot>/robot.yaml). The URDF path is resolved
/// relative to the YAML file and must exist.
RobotDescription loadRobotDescription(const std::string& path);

/// Simulation time stepping.
struct TimingConfig {
  double control_period_s = 0.005;  ///< controller tick (HRP-4: 200 Hz)
  double physics_step_s = 0.001;    ///< physics substep; control period is a multiple of it
};

/// When the harness calls a run a fall (ground truth, evaluated by the simulator).
struct FallDetectionConfig {
  double max_tilt_deg = 30.0;      ///< pelvis tilt from vertical
  double min_com_height_m = 0.45;  ///< COM height above the ground
};

enum class TerrainKind { Flat };
const char* toString(TerrainKind kind);

struct TerrainConfig {
  TerrainKind kind = TerrainKind::Flat;
};

enum class TaskKind { Stand };
const char* toString(TaskKind kind);

struct TaskConfig {
  TaskKind kind = TaskKind::Stand;
  /// Time to move from the initial posture to half-sitting [s] (0 when starting in it).
  double posture_transition_s = 1.0;
};

/// A simulation scenario: robot, world, task, duration (config/scenarios/*.yaml).
struct Scenario {
  std::string name;
  std::string path;  ///< the file it was loaded from
  RobotDescription robot;
  double duration_s = 10.0;
  TimingConfig timing;
  TerrainConfig terrain;
  TaskConfig task;
  FallDetectionConfig fall;
};

Scenario loadScenario(const std::string& path);

}  // namespace softwalk
