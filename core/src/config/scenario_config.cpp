// Scenario YAML -> Scenario (schema documented in config/scenarios/README.md).
#include "yaml_reader.hpp"

#include <cmath>

namespace softwalk {

const char* toString(TerrainKind kind) {
  switch (kind) {
    case TerrainKind::Flat: return "flat";
  }
  return "unknown";
}

const char* toString(TaskKind kind) {
  switch (kind) {
    case TaskKind::Stand: return "stand";
  }
  return "unknown";
}

Scenario loadScenario(const std::string& path) {
  auto root = config::YamlReader::loadFile(path);
  Scenario s;
  s.path = path;
  s.name = root.getString("name");

  const std::string robot = root.getString("robot");
  const std::string robot_path = config::resolvePath(config::directoryOf(path), robot);
  if (!config::fileExists(robot_path)) {
    root.fail("robot", "an existing robot YAML (relative to the scenario file)",
              "\"" + robot + "\" (" + robot_path + " does not exist)");
  }
  s.robot = loadRobotDescription(robot_path);
  s.duration_s = root.getDouble("duration_s", 0.0, 3600.0);

  auto timing = root.optionalChild("timing");
  s.timing.control_period_s = timing.getDouble("control_period_s", 0.005, 1e-4, 0.1);
  s.timing.physics_step_s = timing.getDouble("physics_step_s", 0.001, 1e-5, 0.01);
  const double ratio = s.timing.control_period_s / s.timing.physics_step_s;
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
    timing.fail("control_period_s", "an integer multiple of timing.physics_step_s",
                std::to_string(s.timing.control_period_s) + " s with a physics step of " +
                    std::to_string(s.timing.physics_step_s) + " s");
  }
  timing.finish();

  auto terrain = root.optionalChild("terrain");
  terrain.getChoice("kind", {"flat"}, "flat");
  s.terrain.kind = TerrainKind::Flat;
  terrain.finish();

  auto task = root.optionalChild("task");
  task.getChoice("kind", {"stand"}, "stand");
  s.task.kind = TaskKind::Stand;
  s.task.posture_transition_s = task.getDouble("posture_transition_s", 1.0, 0.0, 60.0);
  task.finish();

  auto fall = root.optionalChild("fall_detection");
  s.fall.max_tilt_deg = fall.getDouble("max_tilt_deg", 30.0, 1.0, 90.0);
  s.fall.min_com_height_m = fall.getDouble("min_com_height_m", 0.45, 0.0, 5.0);
  fall.finish();

  root.finish();
  return s;
}

}  // namespace softwalk
