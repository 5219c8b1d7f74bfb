// A scenario as the simulator runs it: the controller's scenario (softwalk/config.hpp: robot,
// timing, task, soles, controller) plus the world it runs in: physics step, terrain, the
// soft soles' pad grid, sensor noise, the emulated CAN buses and their faults, and when the
// harness calls a run a fall. Keys documented in config/scenarios/README.md; errors are the
// same one-line ConfigError ("<file>:<line>: <key>: expected ...") as the controller's.
// Target softwalk_sim_scenario: no MuJoCo (softwalk-robot reads scenarios with it too).
#pragma once

#include "softwalk/config.hpp"
#include "softwalk/sim/world_options.hpp"

#include <string>
#include <vector>

namespace softwalk::sim {

/// When the harness calls a run a fall (ground truth, evaluated by the simulator).
struct FallDetectionConfig {
  double max_tilt_deg = 30.0;      ///< pelvis tilt from vertical
  double min_com_height_m = 0.45;  ///< COM height above the ground
};

/// One fault the CAN servo emulator injects (softwalk-sim --hal can).
struct CanFaultConfig {
  /// drop | duplicate | delay | corrupt_crc (link, one joint's frames), stuck |
  /// servo_fault (a servo), bus_off (a bus).
  std::string kind;
  std::string direction = "feedback";  ///< link faults: command | feedback | both
  std::string joint;                   ///< link and servo faults: URDF joint name
  std::string bus;                     ///< bus_off: bus name of the bus map
  double at_s = 0.0;                   ///< physics time it starts [s]
  double duration_s = 0.0;             ///< link faults and bus_off; 0: until the end
  int delay_ticks = 2;                 ///< delay: ticks each frame is held back
  std::string servo_fault = "over_temperature";  ///< key "fault": over_temperature |
                                                 ///< driver | encoder | supply_voltage
  /// What must follow (checked by the harness): the safety event kind and the final
  /// safe state (docs/safety.md lists the documented pairs).
  std::string expect_event;
  std::string expect_safe_state;
};

/// Random link faults of the CAN emulator on each cyclic frame it sends (feedback, slow
/// feedback, sensor frames), seeded by --seed (all zero: off).
struct CanLinkNoiseConfig {
  double drop_probability = 0.0;
  double corrupt_probability = 0.0;
};

/// When a push starts: at a time, or at a point of the walk.
enum class PushTrigger {
  Time,        ///< at_s of simulated time
  SingleSupport,  ///< at `fraction` of step `step`'s swing (the WPG's swing progress)
  DoubleSupport,  ///< at `fraction` of the double support before step `step`'s swing
};

/// One push (scenario key `disturbances.pushes[i]`): a constant force on a body of the
/// simulated robot, at the body's centre of mass, world axes, for `duration_s`, with the
/// given impulse. Applied by the simulator only: no sensor or controller input sees it.
struct PushConfig {
  PushTrigger trigger = PushTrigger::Time;
  double at_s = 0.0;        ///< Time: simulated time it starts [s]
  int step = 0;             ///< walk triggers: 0-based footstep (the telemetry's step_index)
  double fraction = 0.5;    ///< walk triggers: of the phase's duration, in [0, 1)
  std::string body;         ///< URDF link; empty: the robot's torso frame
  std::array<double, 3> impulse_Ns{{0.0, 0.0, 0.0}};  ///< world axes [N s]
  double duration_s = 0.1;  ///< force = impulse / duration (rounded to whole control ticks)
};

/// The simulated CAN buses (softwalk-sim --hal can).
struct CanSimConfig {
  std::string bus_map_path;  ///< resolved; default: can_bus.yaml beside the robot YAML
  CanLinkNoiseConfig noise;
  /// Scheduled faults. With faults, softwalk-sim runs one episode per fault (the same
  /// walk, that fault alone), each until the fault's at_s + episode_after_s.
  std::vector<CanFaultConfig> faults;
  double episode_after_s = 1.5;
};

struct SimScenario : Scenario {
  /// Physics step, terrain and soles. The seeds (gravel bed) are set per run from --seed
  /// (hal::mujocoHalOptions in softwalk/sim/mujoco_scenario.hpp).
  WorldOptions world;
  SensorNoiseOptions sensor_noise;  ///< seeded per run from --seed
  CanSimConfig can;
  FallDetectionConfig fall;
  std::vector<PushConfig> pushes;  ///< disturbances.pushes, in file order
};

/// Loads and validates a scenario file with its world. Throws ConfigError.
SimScenario loadSimScenario(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace softwalk::sim
