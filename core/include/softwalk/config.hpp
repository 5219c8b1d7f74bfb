// Configuration loading. YAML is read once at init and validated: a missing file,
// malformed YAML, an unknown key, a wrong type or an out-of-range value throws a
// ConfigError whose message is one line naming the file, the key and what was expected.
// Executables print that line and exit with code 2.
#pragma once

#include "softwalk/controller.hpp"
#include "softwalk/robot_description.hpp"
#include "softwalk/yaml_reader.hpp"  // ConfigError, config::YamlReader

#include <string>

namespace softwalk {

/// Loads a robot YAML (config/robots/<robot>/robot.yaml). The URDF path is resolved
/// relative to the YAML file and must exist.
RobotDescription loadRobotDescription(const std::string& path);

/// The controller's time step.
struct TimingConfig {
  double control_period_s = 0.005;  ///< controller tick (HRP-4: 200 Hz)
};

enum class TaskKind { Stand, Walk };
const char* toString(TaskKind kind);

struct TaskConfig {
  TaskKind kind = TaskKind::Stand;
  /// Time to move from the initial posture to half-sitting [s] (0 when starting in it).
  double posture_transition_s = 1.0;
};

/// The soles the robot wears, as the controller's stiffness model (paper V) sees them: the
/// analytic elastic block of DESIGN.md section 3 is built from this material. The simulator
/// reads the same `soles:` mapping for its pads (softwalk/sim/scenario.hpp).
enum class SoleKind { Rigid, Soft };
const char* toString(SoleKind kind);

struct SoleMaterialConfig {
  SoleKind kind = SoleKind::Rigid;
  double young_modulus_Pa = 0.32e6;  ///< paper VI foam
  double poisson_ratio = 0.31;       ///< paper VI foam
  double thickness_m = 0.03;
};

/// A scenario file as the controller sees it: robot, timing, task, soles and the controller's
/// configuration (config/scenarios/*.yaml; config/scenarios/README.md). The world it runs in
/// (terrain, simulated pads, sensor noise, emulated CAN, fall detection) is the simulator's:
/// softwalk/sim/scenario.hpp reads those keys through a ScenarioExtension.
struct Scenario {
  std::string name;
  std::string path;        ///< the file it was loaded from
  std::string robot_path;  ///< the robot YAML it names
  RobotDescription robot;
  double duration_s = 10.0;
  TimingConfig timing;
  TaskConfig task;
  SoleMaterialConfig soles;
  /// Everything the controller is built with (gains, walk plan, safety), as the file says;
  /// the control period and the sole material above are copied into it by loadScenario().
  ControllerConfig controller;
};

/// The keys of a scenario file that are not the controller's. loadScenario() hands each
/// mapping it shares with the world to the extension before it rejects unknown keys there;
/// without an extension those keys are unknown keys (ConfigError).
class ScenarioExtension {
 public:
  virtual ~ScenarioExtension() = default;
  /// `timing:` (the controller read control_period_s).
  virtual void readTiming(config::YamlReader& timing, const Scenario& so_far) = 0;
  /// `soles:` (the controller read kind and the material).
  virtual void readSoles(config::YamlReader& soles, const Scenario& so_far) = 0;
  /// The top-level mapping, after every controller key.
  virtual void readTopLevel(config::YamlReader& root, const Scenario& so_far) = 0;
};

/// Loads and validates a scenario file (ConfigError on anything wrong). `world` reads the
/// world's keys; nullptr: a file with world keys is refused. `overrides` ("key.path=value",
/// softwalk-sim --set) change the file's tree before it is read (YamlReader::loadFile).
Scenario loadScenario(const std::string& path, ScenarioExtension* world = nullptr,
                      const std::vector<std::string>& overrides = {});


}  // namespace softwalk
