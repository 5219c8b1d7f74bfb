// Configuration loading. YAML is read once at init and validated: a missing file,
// malformed YAML, an unknown key, a wrong type or an out-of-range value throws a
// ConfigError whose message is one line naming the file, the key and what was expected.
// Executables print that line and exit with code 2.
#pragma once

#include "softwalk/controller.hpp"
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

enum class TerrainKind { Flat, Plank, Gravel, PlankToGravel };
const char* toString(TerrainKind kind);

/// The ground (the simulator's terrain; the controller is terrain-blind). Defaults: the
/// simulator's (sim/include/softwalk/sim/world.hpp, docs/simulation.md).
struct TerrainConfig {
  TerrainKind kind = TerrainKind::Flat;
  double plank_thickness_m = 0.02;
  double plank_x_min_m = -1.0;
  double plank_x_max_m = 0.25;   ///< plank_to_gravel: where the gravel starts
  double gravel_x_min_m = -0.5;
  double gravel_x_max_m = 1.0;
  double gravel_y_min_m = -0.5;
  double gravel_y_max_m = 0.5;
  double stone_diameter_min_m = 0.010;
  double stone_diameter_max_m = 0.020;
  double gravel_mean_height_m = 0.02;
  double gravel_top_spread_m = 0.004;
};

enum class TaskKind { Stand, Walk };
const char* toString(TaskKind kind);

struct TaskConfig {
  TaskKind kind = TaskKind::Stand;
  /// Time to move from the initial posture to half-sitting [s] (0 when starting in it).
  double posture_transition_s = 1.0;
};

/// The soles under the feet, for the simulator and the controller's stiffness model.
enum class SoleKind { Rigid, Soft };
const char* toString(SoleKind kind);

struct SoleMaterialConfig {
  SoleKind kind = SoleKind::Rigid;
  double young_modulus_Pa = 0.32e6;  ///< paper VI foam
  double poisson_ratio = 0.31;       ///< paper VI foam
  double thickness_m = 0.03;
  int pads_x = 8;                    ///< simulated pad grid along the sole's length
  int pads_y = 5;                    ///< and across its width
};

/// Seeded sensor noise and bias in the simulator (all zero: off). The seed is --seed.
struct SensorNoiseConfig {
  double joint_position_std_rad = 0.0;
  double joint_velocity_std_radps = 0.0;
  double ft_force_std_N = 0.0;
  double ft_torque_std_Nm = 0.0;
  double ft_force_bias_std_N = 0.0;
  double ft_torque_bias_std_Nm = 0.0;
  double imu_gyro_std_radps = 0.0;
  double imu_gyro_bias_std_radps = 0.0;
  double imu_orientation_std_rad = 0.0;
  double imu_accel_std_mps2 = 0.0;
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

/// The simulated CAN buses (softwalk-sim --hal can).
struct CanSimConfig {
  std::string bus_map_path;  ///< resolved; default: can_bus.yaml beside the robot YAML
  CanLinkNoiseConfig noise;
  /// Scheduled faults. With faults, softwalk-sim runs one episode per fault (the same
  /// walk, that fault alone), each until the fault's at_s + episode_after_s.
  std::vector<CanFaultConfig> faults;
  double episode_after_s = 1.5;
};

/// A simulation scenario: robot, world, task, duration (config/scenarios/*.yaml).
struct Scenario {
  std::string name;
  std::string path;        ///< the file it was loaded from
  std::string robot_path;  ///< the robot YAML it names
  RobotDescription robot;
  double duration_s = 10.0;
  TimingConfig timing;
  TerrainConfig terrain;
  TaskConfig task;
  FallDetectionConfig fall;
  SoleMaterialConfig soles;
  SensorNoiseConfig sensor_noise;
  CanSimConfig can;
  /// Everything the controller is built with (gains, walk plan, safety); the timing and
  /// the sole model above are copied into it by loadScenario().
  ControllerConfig controller;
};

Scenario loadScenario(const std::string& path);

}  // namespace softwalk
