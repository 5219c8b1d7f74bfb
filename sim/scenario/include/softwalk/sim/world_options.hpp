// What the simulated world is made of, as plain data: the terrain, the soles, the physics
// step, the sensor imperfections. The scenario loader (softwalk/sim/scenario.hpp) fills these
// without MuJoCo; buildWorld() (softwalk/sim/world.hpp) and the MuJoCo HAL turn them into a
// model. Target softwalk_sim_scenario: no MuJoCo here.
#pragma once

#include <cstdint>
#include <limits>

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
  /// grid of pads, each a small body on a slide joint along the sole normal with a spring
  /// and a damper (a Winkler foundation calibrated from E, the thickness and the sole
  /// rectangle) and its own collision sphere. The sole frame stays where the URDF puts it
  /// (the rigid foot's bottom face); the unloaded contact surface is thickness_m below it.
  SoftPads,
};
const char* toString(SoleKind kind);

/// The soft sole (SoleKind::SoftPads). Defaults: the paper's foam (VI: E = 0.32 MPa,
/// nu = 0.31) in a 30 mm layer, 8 x 5 pads over RobotDescription::sole's rectangle.
struct SoftSoleOptions {
  double young_modulus_Pa = 0.32e6;
  double poisson_ratio = 0.31;
  double thickness_m = 0.03;  ///< unloaded thickness h [m]
  int pads_x = 8;             ///< pads along the sole's x (length)
  int pads_y = 5;             ///< pads along the sole's y (width)
  /// Radius of each pad's collision sphere [m]; <= 0: 0.4 x the smaller pad pitch.
  double pad_radius_m = 0.0;
  /// Kelvin-Voigt loss model: each pad's damper is c = retardation_time_s * k_pad, i.e. a
  /// loss factor eta = omega * retardation_time_s at angular frequency omega.
  double retardation_time_s = 0.01;
  /// Mass of all the pads of one sole [kg], taken out of the foot link's mass.
  double pads_mass_kg = 0.1;
  /// Each pad's slide-joint armature [kg]: inertia of the pad mode that does not weigh.
  /// < 0 (default): chosen so that sqrt(k_pad / (m_pad + armature)) * timestep = pad_omega_dt.
  double pad_armature_kg = -1.0;
  double pad_omega_dt = 0.25;      ///< target of the automatic armature [-]
  double max_pad_omega_dt = 0.5;   ///< buildWorld() rejects pads stepped coarser than this [-]
  /// Pad-ground contact: MuJoCo's constraint impedance (solimp dmin = dmax) and time constant
  /// (<= 0: two physics steps, MuJoCo's minimum). Both make the contact much stiffer than a
  /// pad so that the sole's compliance is the calibrated spring (docs/simulation.md).
  double contact_impedance = 0.99;
  double contact_timeconst_s = 0.0;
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

struct WorldOptions {
  double timestep_s = 0.001;  ///< physics step [s]
  Integrator integrator = Integrator::Euler;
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
