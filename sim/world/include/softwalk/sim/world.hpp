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
//   - the terrain (TerrainKind: floor plane, board, gravel height field), and contacts
//     between the terrain and the feet only;
//   - with SoleKind::SoftPads, on each sole frame's body a set of compliant pads (sphere
//     geoms `<sole>_pad<i>` whose contacts are calibrated springs and dampers, no DOFs) that
//     are the foot's only contact geoms (docs/simulation.md).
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
//     their mass (if they have any) out of the foot link so the robot's mass is kept.
#pragma once

#include "softwalk/robot_description.hpp"
#include "softwalk/sim/world_options.hpp"

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace softwalk::sim {


/// What the simulated sole really is, computed from the pad layout (or the analytic block
/// for comparison). Moments and rotations about the sole frame's axes through the pads'
/// stiffness centroid (the sole frame origin for a centred layout). All zero for a rigid sole.
struct SoleModel {
  double vertical_N_per_m = 0.0;  ///< sum of the pad springs
  double roll_Nm_per_rad = 0.0;   ///< about the sole x axis: sum k_i y_i^2
  double pitch_Nm_per_rad = 0.0;  ///< about the sole y axis: sum k_i x_i^2
  /// The continuum block: E A / h, E l w^3 / (12 h), E w l^3 / (12 h), G A / h.
  double analytic_vertical_N_per_m = 0.0;
  double analytic_roll_Nm_per_rad = 0.0;
  double analytic_pitch_Nm_per_rad = 0.0;
  double analytic_shear_N_per_m = 0.0;  ///< not modelled: pads have no shear spring
  double thickness_m = 0.0;             ///< unloaded contact surface below the sole frame [m]
  int num_pads = 0;
  double pad_stiffness_N_per_m = 0.0;  ///< largest pad spring
  double pad_damping_Ns_per_m = 0.0;   ///< of that pad
};

/// One pad of a soft sole, in its sole frame.
struct SolePad {
  double x_m = 0.0;  ///< pad centre in the sole frame [m]
  double y_m = 0.0;
  double area_m2 = 0.0;  ///< share of the sole area it carries [m^2]
  double stiffness_N_per_m = 0.0;  ///< E area / h
  double damping_Ns_per_m = 0.0;   ///< retardation_time_s * stiffness
  std::string geom;  ///< MuJoCo geom name (set by buildWorld): a sphere fixed to the sole
};

/// The pads of one sole (SoftSoleOptions::layout over RobotDescription::sole's rectangle):
/// positions, the share of the sole each carries (area A_i), spring E A_i / h, damper
/// retardation_time_s E A_i / h. Throws std::invalid_argument on bad options.
std::vector<SolePad> layoutSolePads(const SoleGeometry& sole, const SoftSoleOptions& options);

/// The stiffness of a pad layout (vertical, roll, pitch about the pads' stiffness centroid)
/// beside the continuum block's.
SoleModel computeSoleModel(const SoleGeometry& sole, const SoftSoleOptions& options,
                           const std::vector<SolePad>& pads);

/// MuJoCo contact parameters that make a pad's contact the spring k and damper c (force per
/// penetration and per penetration rate along the contact normal, in static equilibrium
/// exactly): direct-mode solref (-k (1 - d) A, -c (1 - d) A) with the constant impedance d
/// and A = the contact's diagonal inverse-inertia approximation (body_invweight0 of the pad's
/// body, the ground's being zero). See docs/simulation.md for the derivation.
struct PadContactParameters {
  double solref[2] = {0.0, 0.0};
  double impedance = 0.0;  ///< solimp d0 = dwidth
};
PadContactParameters padContactParameters(double stiffness_N_per_m, double damping_Ns_per_m,
                                          double impedance, double inverse_weight);

/// A generated gravel bed: heights on a regular grid, row-major, row = y, column = x.
struct GravelField {
  int nrow = 0;  ///< along y
  int ncol = 0;  ///< along x
  double x_min_m = 0.0;
  double y_min_m = 0.0;
  double cell_x_m = 0.0;
  double cell_y_m = 0.0;
  std::vector<double> height_m;  ///< surface height above the floor [m], nrow * ncol
  int num_stones = 0;
  /// Height at (x, y) in the field's frame, interpolated on the triangles MuJoCo collides
  /// with; NaN outside the grid.
  double heightAt(double x_m, double y_m) const;
};

/// Generates the bed (deterministic in options.seed). Throws std::invalid_argument on bad options.
GravelField generateGravel(const GravelOptions& options);


/// One actuated joint of the generated model (URDF order), with the limits the HAL
/// enforces on commands.
struct ActuatedJoint {
  std::string name;
  bool position_limited = false;
  double lower_rad = 0.0;
  double upper_rad = 0.0;
  double effort_limit_Nm = 0.0;        ///< <= 0: unlimited (URDF gave none)
  double velocity_limit_radps = 0.0;   ///< <= 0: unlimited (URDF gave none)
  double reference_rad = 0.0;          ///< half-sitting (within the limits): the posture of checks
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
  /// The sole each foot really has (per Side index); zeros for SoleKind::RigidFootBox.
  std::array<SoleModel, 2> sole_model{};
  /// The pads of each soft sole, in sole-frame coordinates with their MuJoCo names (empty
  /// for a rigid sole).
  std::array<std::vector<SolePad>, 2> sole_pads;
  /// Unloaded distance from the sole frame down to the contact surface, per Side index [m]
  /// (0 for a rigid sole). A robot standing unloaded has its sole frames this high above
  /// the ground.
  std::array<double, 2> sole_thickness_m{{0.0, 0.0}};
  /// The gravel bed (TerrainKind::Gravel, PlankToGravel), copied into mjModel::hfield_data
  /// by finishLoadedModel(); empty otherwise.
  GravelField gravel;
};

// Contact filter bits: a contact exists when (a.contype & b.conaffinity) or
// (b.contype & a.conaffinity) is non-zero. Feet meet the ground, nothing else meets
// anything (the feet do not collide with each other either).
inline constexpr int kGroundContype = 1;
inline constexpr int kGroundConaffinity = 2;
inline constexpr int kFootContype = 2;
inline constexpr int kFootConaffinity = 1;
/// Thickness of the rigid sole box (SoleKind::RigidFootBox) built from the robot
/// description's sole rectangle above each sole frame [m] (HRP-4's foot plate).
inline constexpr double kRigidSoleThickness_m = 0.03;

// Sensor names in the generated model.
std::string forceSensorName(const std::string& ft_frame);   ///< MuJoCo `force` on the site
std::string torqueSensorName(const std::string& ft_frame);  ///< MuJoCo `torque` on the site
std::string imuQuatSensorName(const std::string& imu_frame);
std::string imuGyroSensorName(const std::string& imu_frame);
std::string imuAccelSensorName(const std::string& imu_frame);
inline constexpr const char* kComPosSensorName = "robot_com_pos";  ///< subtreecom of root
inline constexpr const char* kComVelSensorName = "robot_com_vel";  ///< subtreelinvel of root
inline constexpr const char* kGroundGeomName = "ground";     ///< the floor plane
inline constexpr const char* kPlankGeomName = "plank";       ///< the board (box)
inline constexpr const char* kGravelGeomName = "gravel";     ///< the bed (hfield geom)
inline constexpr const char* kGravelHfieldName = "gravel_hfield";

/// Parses desc.urdf_path and writes the MJCF. Throws std::invalid_argument /
/// std::runtime_error with one line naming the file and what is wrong (unreadable URDF,
/// missing frame, an F/T frame that does not cut the leg above its sole, a foot with no
/// collision geometry, bad options). Whether Euler can step the servos needs the compiled
/// model: finishLoadedModel() checks it.
WorldModel buildWorld(const RobotDescription& desc, const WorldOptions& options);

/// To be called once on the model MuJoCo loaded from world.mjcf: checks that it is the
/// model the world describes (actuators, sensors, ground) and fills what MuJoCo 2.2 cannot
/// read from XML or what needs the compiled model: the gravel's elevations, and the soft
/// sole pads' contact parameters (padContactParameters() with the compiled
/// body_invweight0). With Integrator::Euler it checks that the step can hold the servos
/// (on the robot's inverse mass matrix at half-sitting, see sim/world/world.cpp). Throws
/// std::runtime_error naming what does not match or what is unstable.
void finishLoadedModel(const WorldModel& world, mjModel* model);

/// Height of the ground surface below (x, y) in world [m]: the highest of the floor, the
/// plank and the gravel bed there (the bed as MuJoCo's triangulated height field).
double groundHeightAt(const WorldModel& world, double x_world, double y_world);

/// Replaces MuJoCo's sphere-vs-height-field collision (mjCOLLISIONFUNC, public in MuJoCo
/// 2.2's mujoco.h) by an exact closest-point one that makes one contact per sphere instead
/// of one per triangle prism (see sim/world/terrain.cpp). Process-wide; called by
/// finishLoadedModel() for worlds with a gravel bed. Idempotent.
void installSphereHfieldCollision();

/// Geom user data of a soft-sole pad: (1, friction impedance, friction time constant [s]).
inline constexpr int kPadUserFields = 4;

/// Makes the friction rows of every pad contact (a geom whose user data starts with 1, see
/// kPadUserFields) a standard rigid contact's instead of the foam's: installs mjcb_passive
/// (process-wide, see sim/world/soft_sole.cpp for why). Called by finishLoadedModel() for
/// worlds with soft soles. Idempotent; throws std::runtime_error if mjcb_passive is taken.
void installSoftPadFriction();

/// Same, from URDF text already in memory (urdf_name is used in messages only).
WorldModel buildWorldFromUrdfString(const std::string& urdf_xml, const std::string& urdf_name,
                                    const RobotDescription& desc, const WorldOptions& options);

}  // namespace softwalk::sim
