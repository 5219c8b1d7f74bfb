// The simulated world: an MJCF document generated from the robot's URDF (the same file
// the controller's kinematic model reads) plus the RobotDescription and WorldOptions.
//
// What the generated model contains, and the names the MuJoCo HAL relies on:
//   - every URDF link is a MuJoCo body of the same name (fixed joints included, never
//     fused) and carries a site of the same name at the link frame, so every URDF frame
//     (soles, F/T sensors, IMU) exists by name; the URDF root gets a free joint; (an F/T
//     frame that is a leaf fixed on the foot has its site on the foot body instead, at the
//     same pose, see WorldModel::ft_sensor_body);
//   - every revolute/continuous/prismatic URDF joint is a MuJoCo joint of the same name
//     with armature and viscous damping from the servo model, and one PD position servo
//     (a `general` actuator named like the joint, effort-limited, see buildWorld());
//   - a 6-axis F/T sensor at each RobotDescription::ft_sensor_frames site, an IMU at
//     RobotDescription::imu_frame, the robot's COM position/velocity (sensor names below);
//   - the ground, and contacts between the ground and the feet only.
//
// Extension points (what changes when a terrain or a sole model is added; the HAL does
// not change because it only uses the names above and the foot subtrees):
//   - TerrainKind + one options struct per kind in WorldOptions + one emitter (emitTerrain()
//     in sim/world/world.cpp) writing <asset> and <worldbody> XML. Ground geoms use
//     kGroundContype/kGroundConaffinity so that only feet touch them. Terrain data MuJoCo
//     2.2 cannot read from XML (height-field elevations) goes into WorldModel and is copied
//     into mjModel::hfield_data by finishLoadedModel(), which the HAL calls after loading;
//     groundHeightAt() answers for the new kind.
//   - SoleKind + its options: a sole model replaces the foot's collision geoms by its own
//     bodies/geoms inside the subtree of the F/T sensor body (so the F/T sensor still sees
//     the whole sole load and the HAL's per-foot contact sum still finds them), and takes
//     their mass out of the foot link so the robot's mass is kept.
#pragma once

#include "softwalk/robot_description.hpp"

#include <mujoco/mujoco.h>

#include <array>
#include <string>
#include <vector>

namespace softwalk::sim {

/// Ground models. Only the kinds listed here are implemented.
enum class TerrainKind { Flat };
const char* toString(TerrainKind kind);

struct FlatTerrainOptions {
  double height_m = 0.0;  ///< ground plane height in world [m]
};

/// How the feet touch the ground. Only the kinds listed here are implemented.
enum class SoleKind {
  /// The foot's own URDF collision box, rigid; contact softness only from MuJoCo's
  /// constraint solver (solref below), i.e. a flat rigid sole.
  RigidFootBox,
};
const char* toString(SoleKind kind);

/// MuJoCo integrator (see sim/world/world.cpp for the trade-off).
enum class Integrator {
  /// Semi-implicit Euler: joint damping implicit, servo kd explicit. About twice as fast;
  /// buildWorld() checks every servo against its explicit stability bound.
  Euler,
  /// Implicit in velocity: servo kd implicit too; for gains Euler cannot step.
  Implicit,
};
const char* toString(Integrator integrator);

struct WorldOptions {
  double timestep_s = 0.001;  ///< physics step [s]
  Integrator integrator = Integrator::Euler;
  double gravity_mps2 = 9.81;
  TerrainKind terrain = TerrainKind::Flat;
  FlatTerrainOptions flat;
  SoleKind sole = SoleKind::RigidFootBox;
  /// Time constant of MuJoCo's contact spring-damper for rigid contacts [s] (solref[0]).
  /// MuJoCo needs at least 2 physics steps; the builder uses max(this, 2 * timestep_s).
  double rigid_contact_timeconst_s = 0.005;
  /// Constraint solver iterations per step (Newton converges in a few; this bounds it).
  int solver_iterations = 50;
};

/// One actuated joint of the generated model (URDF order), with the limits the HAL
/// enforces on commands.
struct ActuatedJoint {
  std::string name;
  bool position_limited = false;
  double lower_rad = 0.0;
  double upper_rad = 0.0;
  double effort_limit_Nm = 0.0;        ///< <= 0: unlimited (URDF gave none)
  double velocity_limit_radps = 0.0;   ///< <= 0: unlimited (URDF gave none)
  ServoModel servo;
};

/// The generated world: the MJCF text and what was learned from the URDF while writing it.
struct WorldModel {
  WorldOptions options;  ///< what it was built with
  std::string mjcf;
  std::string root_body;              ///< URDF root link, the body with the free joint
  std::vector<ActuatedJoint> joints;  ///< one position servo each, URDF traversal order
  std::vector<std::string> frames;    ///< every URDF link name (a body and a site each)
  double total_mass_kg = 0.0;         ///< sum of URDF link masses
  /// Per Side index: the body whose interaction with its parent the F/T sensor measures
  /// (the F/T frame's link when the sole is below it, else the nearest ancestor through
  /// fixed joints that holds the sole, e.g. the foot link carrying a leaf F/T frame). The
  /// F/T site (named like the frame, at the frame's pose) is on this body, and its subtree
  /// is "the foot": the geoms that touch the ground.
  std::array<std::string, 2> ft_sensor_body;
  /// Mass below each F/T sensor (ft_sensor_body's subtree), per Side index [kg].
  std::array<double, 2> mass_below_ft_kg{{0.0, 0.0}};
  int njmax = 0;    ///< constraint rows the model was sized for
  int nconmax = 0;  ///< contacts the model was sized for
};

// Contact filter bits: a contact exists when (a.contype & b.conaffinity) or
// (b.contype & a.conaffinity) is non-zero. Feet meet the ground, nothing else meets
// anything (the feet do not collide with each other either).
inline constexpr int kGroundContype = 1;
inline constexpr int kGroundConaffinity = 2;
inline constexpr int kFootContype = 2;
inline constexpr int kFootConaffinity = 1;

// Sensor names in the generated model.
std::string forceSensorName(const std::string& ft_frame);   ///< MuJoCo `force` on the site
std::string torqueSensorName(const std::string& ft_frame);  ///< MuJoCo `torque` on the site
std::string imuQuatSensorName(const std::string& imu_frame);
std::string imuGyroSensorName(const std::string& imu_frame);
std::string imuAccelSensorName(const std::string& imu_frame);
inline constexpr const char* kComPosSensorName = "robot_com_pos";  ///< subtreecom of root
inline constexpr const char* kComVelSensorName = "robot_com_vel";  ///< subtreelinvel of root
inline constexpr const char* kGroundGeomName = "ground";

/// Parses desc.urdf_path and writes the MJCF. Throws std::invalid_argument /
/// std::runtime_error with one line naming the file and what is wrong (unreadable URDF,
/// missing frame, an F/T frame that does not cut the leg above its sole, a foot with no
/// collision geometry, a servo Euler cannot step stably, bad options).
WorldModel buildWorld(const RobotDescription& desc, const WorldOptions& options);

/// To be called once on the model MuJoCo loaded from world.mjcf: checks that it is the
/// model the world describes (actuators, sensors, ground) and fills what MuJoCo 2.2 cannot
/// read from XML. Throws std::runtime_error naming what does not match.
void finishLoadedModel(const WorldModel& world, mjModel* model);

/// Height of the ground surface below (x, y) in world [m].
double groundHeightAt(const WorldModel& world, double x_world, double y_world);

/// Same, from URDF text already in memory (urdf_name is used in messages only).
WorldModel buildWorldFromUrdfString(const std::string& urdf_xml, const std::string& urdf_name,
                                    const RobotDescription& desc, const WorldOptions& options);

}  // namespace softwalk::sim
