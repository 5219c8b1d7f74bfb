// What the simulated world is made of, as plain data: the terrain, the soles, the physics
// step, the sensor imperfections. The scenario loader (softwalk/sim/scenario.hpp) fills these
// without MuJoCo; buildWorld() (softwalk/sim/world.hpp) and the MuJoCo HAL turn them into a
// model. Target softwalk_sim_scenario: no MuJoCo here.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace softwalk::sim {

/// Ground models. Every kind has the floor plane (FlatTerrainOptions::height_m, geom
/// kGroundGeomName); the others add to it.
enum class TerrainKind {
  Flat,           ///< the floor plane only
  Plank,          ///< the floor plus a rigid board (PlankOptions): a step of its thickness
  Gravel,         ///< the floor plus a seeded bed of stones (GravelOptions), a height field
  PlankToGravel,  ///< the board for x < plank.x_max_m, the gravel bed after it (paper's video)
};
const char* toString(TerrainKind kind);

struct FlatTerrainOptions {
  double height_m = 0.0;  ///< floor plane height in world [m]
};

/// A rigid board lying on the floor, axis-aligned with the world.
struct PlankOptions {
  double thickness_m = 0.02;  ///< board thickness: its top is floor + thickness [m]
  double x_min_m = -1.0;      ///< rear end in world x [m]
  double x_max_m = 0.25;      ///< front end in world x [m]; PlankToGravel: where the gravel starts
  double y_min_m = -0.5;      ///< [m]
  double y_max_m = 0.5;       ///< [m]
};

/// A bed of rounded stones on the floor, as a MuJoCo height field over a rectangle of the
/// floor. Stones are ellipsoids of random horizontal diameter in [stone_diameter_min_m,
/// stone_diameter_max_m], piled several layers deep at random places; the surface is the
/// top of the pile (see sim/world/terrain.cpp). Same options and seed -> the same terrain,
/// bit for bit; another seed -> other stones.
struct GravelOptions {
  uint64_t seed = 1;
  double x_min_m = -0.5;  ///< patch rectangle in world [m]
  double x_max_m = 1.0;
  double y_min_m = -0.5;
  double y_max_m = 0.5;
  double cell_m = 0.0025;  ///< height-field grid spacing [m] (<= 3 mm for 10 mm stones)
  double stone_diameter_min_m = 0.010;
  double stone_diameter_max_m = 0.020;
  /// Mean surface height above the floor [m]. With PlankToGravel the default equals the
  /// default plank thickness: the board's top and the gravel's mean level match.
  double mean_height_m = 0.02;
  /// Spread of the stones' top heights (uniform, peak to peak) [m]; with the valleys
  /// between stones it gives the bed's relief (about 10 mm peak to valley under a sole with
  /// the defaults, see docs/simulation.md).
  double top_spread_m = 0.004;
  /// Stone count = coverage * patch area / mean stone footprint (layers of the pile).
  double coverage = 3.0;
  /// Cells with x below this are a flat bed at mean_height_m (a levelled start area);
  /// -infinity (the default): gravel everywhere, as in the paper.
  double flat_until_x_m = -std::numeric_limits<double>::infinity();
};

/// How the feet touch the ground.
enum class SoleKind {
  /// The foot's own URDF collision box, rigid; contact softness only from MuJoCo's
  /// constraint solver (solref below), i.e. a flat rigid sole.
  RigidFootBox,
  /// A compliant layer of thickness SoftSoleOptions::thickness_m under the sole frame: a
  /// set of pads, each a collision sphere fixed to the sole whose contact with the ground is
  /// a calibrated linear spring and damper along the contact normal (a Winkler foundation
  /// calibrated from E, the thickness and the sole rectangle; no extra DOF). The sole frame
  /// stays where the URDF puts it (the rigid foot's bottom face); the unloaded contact
  /// surface is thickness_m below it.
  SoftPads,
};
const char* toString(SoleKind kind);

/// Where the pads of a soft sole sit and what share of the sole each carries.
enum class PadLayout {
  /// pads_x * pads_y equal cells tiling the rectangle, one pad at each cell centre carrying
  /// its cell: the roll and pitch stiffness are (1 - 1/n^2) of the elastic block's.
  Cells,
  /// pads_x * pads_y nodes of a regular grid that includes the sole's edges and corners,
  /// weighted by the composite Simpson rule along each axis (odd counts only): vertical,
  /// roll and pitch stiffness equal the elastic block's exactly, and the CoP can reach the
  /// sole's edges.
  Nodes,
  /// Five pads: the four corners of the sole (1/12 of it each) and its centre (2/3). The
  /// smallest rule with nodes on the corners that integrates 1, x, y, x^2, y^2 and xy over
  /// the rectangle exactly: vertical, roll and pitch stiffness equal the elastic block's
  /// (as Nodes 3 x 3) and the CoP reaches the whole sole, with 5 contacts a foot instead of
  /// 9 (a coarser sampling of uneven ground; docs/simulation.md). pads_x and pads_y are
  /// not used.
  CornersCentre,
};
const char* toString(PadLayout layout);

/// The soft sole (SoleKind::SoftPads). Defaults: the paper's foam (VI: E = 0.32 MPa,
/// nu = 0.31) in a 30 mm layer, 3 x 3 Simpson-weighted pads over RobotDescription::sole's
/// rectangle (docs/simulation.md).
struct SoftSoleOptions {
  double young_modulus_Pa = 0.32e6;
  double poisson_ratio = 0.31;
  double thickness_m = 0.03;  ///< unloaded thickness h [m]
  PadLayout layout = PadLayout::Nodes;
  int pads_x = 3;  ///< pads along the sole's x (length)
  int pads_y = 3;  ///< pads along the sole's y (width)
  /// Radius of each pad's collision sphere [m]: the scale at which a pad sees the terrain
  /// (a pad rests on stone tops, it does not reach into gaps narrower than itself).
  double pad_radius_m = 0.01;
  /// Kelvin-Voigt loss model: each pad's damper is c = retardation_time_s * k_pad, i.e. a
  /// loss factor eta = omega * retardation_time_s at angular frequency omega.
  double retardation_time_s = 0.01;
  /// MuJoCo constraint impedance d of the pad contacts (solimp d0 = dwidth). Moving, the
  /// solver adds an inertia-like term to the calibrated spring-damper whose relative size
  /// grows with d (about 35 d on the sole rig, 14 d for a HRP-4 foot, its pads together);
  /// 1e-4, MuJoCo's smallest, makes the contact the spring-damper itself within 1 %.
  double contact_impedance = 1e-4;
  /// The pads' friction (installSoftPadFriction(), sim/world/soft_sole.cpp): regularised
  /// Coulomb friction. A pad sticks with a tangential force of up to friction * its normal
  /// force; below that it creeps at (tangential force / (friction * normal force)) times this
  /// speed [m/s] (the stiction speed; a whole sole carrying 5 % of its load sideways creeps
  /// at 1/14 of it). MuJoCo 2.2 would give the friction rows the foam's softness instead.
  double friction_stiction_speed_mps = 1e-3;
  /// Time constant of the friction rows' velocity servo [s] (<= 0: two physics steps, MuJoCo's
  /// minimum for a stable reference acceleration).
  double friction_timeconst_s = 0.0;
};

/// MuJoCo integrator (see sim/world/world.cpp for the trade-off).
enum class Integrator {
  /// Semi-implicit Euler: joint damping implicit, servo kd explicit. About twice as fast;
  /// buildWorld() checks every servo against its explicit stability bound.
  Euler,
  /// Implicit in velocity: servo kd implicit too; for gains Euler cannot step.
  Implicit,
};
const char* toString(Integrator integrator);

/// Where each servo's velocity gain kd acts (see sim/world/world.cpp).
enum class ServoDamping {
  /// In the actuator: tau = kp (q* - q) + kd (qd* - qd) + tau_ff, clamped at the effort as a
  /// whole. Under the Euler integrator kd is explicit, which bounds the physics step.
  Actuator,
  /// kd as joint damping, which MuJoCo's Euler step treats implicitly (stable at any kd, the
  /// step is then bounded by kp alone); the actuator keeps kp (q* - q) + kd qd* + tau_ff. The
  /// effort still bounds the servo's whole torque: the HAL shifts the actuator's force range
  /// by kd qd at every write(), so that actuator minus kd qd stays within the effort.
  Joint,
};
const char* toString(ServoDamping damping);

/// How the simulated robot differs from the robot description the controller loads
/// (scenario key `plant:`). Only the simulator is built from these; the controller keeps
/// the unmodified description. All neutral (1, none) by default.
struct PlantOptions {
  double mass_scale = 1.0;  ///< every link's mass and inertia tensor
  /// Per-link factors on top of mass_scale, by URDF link name (mass and inertia).
  std::vector<std::pair<std::string, double>> link_mass_scale;
  /// Shifts of a link's centre of mass in its link frame [m], by URDF link name.
  std::vector<std::pair<std::string, std::array<double, 3>>> com_offset_m;
  double sole_stiffness_scale = 1.0;  ///< the soft pads' springs and dampers (Young's modulus)
  double servo_stiffness_scale = 1.0;  ///< every servo's kp
  double servo_damping_scale = 1.0;    ///< every servo's kd
  double friction_scale = 1.0;         ///< the sole-ground friction coefficient
  /// A change of every servo's gains during the episode (`plant.servo_changes[i]`): from
  /// at_s on, kp and kd are the description's times these factors (replacing
  /// servo_stiffness_scale / servo_damping_scale). A drop only: at most the initial scales,
  /// since the physics step was checked against the initial servos.
  struct ServoChange {
    double at_s = 0.0;
    double stiffness_scale = 1.0;
    double damping_scale = 1.0;
  };
  std::vector<ServoChange> servo_changes;  ///< in time order
  bool perturbed() const {
    return mass_scale != 1.0 || !link_mass_scale.empty() || !com_offset_m.empty() || sole_stiffness_scale != 1.0 ||
           servo_stiffness_scale != 1.0 || servo_damping_scale != 1.0 || friction_scale != 1.0 ||
           !servo_changes.empty();
  }
};

struct WorldOptions {
  double timestep_s = 0.001;  ///< physics step [s]
  Integrator integrator = Integrator::Euler;
  ServoDamping servo_damping = ServoDamping::Actuator;
  double gravity_mps2 = 9.81;
  TerrainKind terrain = TerrainKind::Flat;
  FlatTerrainOptions flat;
  PlankOptions plank;    ///< TerrainKind::Plank, PlankToGravel
  GravelOptions gravel;  ///< TerrainKind::Gravel, PlankToGravel
  SoleKind sole = SoleKind::RigidFootBox;
  SoftSoleOptions soft_sole;  ///< SoleKind::SoftPads
  /// Time constant of MuJoCo's contact spring-damper for rigid contacts [s] (solref[0]):
  /// the rigid foot box and the terrain. MuJoCo needs at least 2 physics steps; the builder
  /// uses max(this, 2 * timestep_s).
  double rigid_contact_timeconst_s = 0.005;
  /// Constraint solver iterations per step (Newton converges in a few; this bounds it).
  int solver_iterations = 50;
  /// Newton's convergence tolerance (MuJoCo's relative cost improvement / gradient).
  double solver_tolerance = 1e-10;
  PlantOptions plant;  ///< the simulated robot's departures from its description
};

/// Optional sensor imperfections of the simulated robot, all off (zero) by default. White
/// noise is Gaussian with the given standard deviation, drawn afresh at every read(); biases
/// are drawn once per sensor axis at configure() (Gaussian with the given standard
/// deviation) and held. A seeded generator (restarted at every configure()) makes runs
/// reproducible bit for bit.
struct SensorNoiseOptions {
  uint64_t seed = 0;
  double joint_position_std_rad = 0.0;       ///< encoder noise
  double joint_velocity_std_radps = 0.0;
  double ft_force_std_N = 0.0;               ///< per axis, sensor frame
  double ft_torque_std_Nm = 0.0;
  double ft_force_bias_std_N = 0.0;          ///< per sensor and axis, held
  double ft_torque_bias_std_Nm = 0.0;
  double imu_gyro_std_radps = 0.0;           ///< per axis, IMU frame
  double imu_gyro_bias_std_radps = 0.0;      ///< per axis, held
  double imu_orientation_std_rad = 0.0;      ///< small random rotation about each IMU axis
  double imu_accel_std_mps2 = 0.0;
  bool enabled() const {
    return joint_position_std_rad > 0 || joint_velocity_std_radps > 0 || ft_force_std_N > 0 ||
           ft_torque_std_Nm > 0 || ft_force_bias_std_N > 0 || ft_torque_bias_std_Nm > 0 ||
           imu_gyro_std_radps > 0 || imu_gyro_bias_std_radps > 0 || imu_orientation_std_rad > 0 ||
           imu_accel_std_mps2 > 0;
  }
};

}  // namespace softwalk::sim
