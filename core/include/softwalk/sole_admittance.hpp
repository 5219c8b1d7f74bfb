// Floor reaction force control of one foot by admittance (paper section V).
//
// Vectors, eq. (13), all in the SOLE frame of the foot's reference pose (origin at the
// centre of the sole's contact surface, x forward, y left, z up):
//   mu    = [F_x, F_y, F_z, x_CoP, y_CoP, Gamma_z]  (N, N, N, m, m, Nm): the wrench the
//           ground exerts on the foot, as force, CoP position and torsion about z;
//   delta = [P_x, P_y, P_z, Theta_x, Theta_y, Theta_z] (m, m, m, rad, rad, rad): the offset
//           of the foot from its reference pose (translation, small rotation vector)
//           that the whole-body kinematics adds to the foot target.
//
// Sole stiffness, eq. (14) mu' = J delta', linearised at mu0 = [0, 0, F_z0, 0, 0, 0] (the
// paper's nominal: CoP at the sole centre, no torsion). Built row by row from five
// stiffnesses (the analytic elastic block of DESIGN.md section 3 or identified values):
//   F_x     row: dF_x/dP_x         = -k_shear            [N/m]   (moving the foot forward
//                                                                 shears the sole, the
//                                                                 ground pushes back)
//   F_y     row: dF_y/dP_y         = -k_shear            [N/m]
//   F_z     row: dF_z/dP_z         = -k_vertical         [N/m]   (raising the foot
//                                                                 unloads the sole)
//   x_CoP   row: dx_CoP/dTheta_y   = +k_pitch / F_z0     [m/rad]
//   y_CoP   row: dy_CoP/dTheta_x   = -k_roll / F_z0      [m/rad]
//   Gamma_z row: dGamma_z/dTheta_z = -k_torsion          [Nm/rad]
// all other entries zero. The CoP rows: with moments about the sole origin,
// M_x = sum(y f_z) and M_y = -sum(x f_z), so y_CoP = +M_x / F_z and x_CoP = -M_y / F_z
// (note the signs: not -M_x / F_z). A roll Theta_x > 0 lifts the left edge (+y) and
// presses the right one, dM_x = -k_roll dTheta_x, so the CoP moves right; a pitch
// Theta_y > 0 lowers the toes, dM_y = -k_pitch dTheta_y, so the CoP moves forward. At
// mu0 (M = 0) the F_z change does not move the CoP to first order, and a rotation about
// the sole centre does not change F_z, so J is a signed permutation of a diagonal.
//
// Vertical-force dependence, eq. (15): J(F_z) = J(mu0) diag(I_3, k_f I_3), k_f = F_z/F_z0
// saturated per phase (paper VI: [0.5, 1.5] in double support, fixed 0.9 in single).
//
// Load-scheduled CoP rows (load_scheduled_cop, docs/admittance.md finding 1): eq. (15)
// keeps F_z0 in the CoP rows and scales them by k_f, dx_CoP/dTheta_y = k_f k_pitch / F_z0.
// On a linear sole the CoP is x_CoP = k_pitch Theta_y / F_z, so the true row is
// k_pitch / F_z and the loop gain of eq. (15) is F_z0 / (k_f F_z) times the design: x4 on
// a DSP foot at F_z = F_z0 / 2 (k_f saturated at 0.5), x0.56 in SSP (F_z = 2 F_z0,
// k_f = 0.9). With the switch on, the CoP rows use the measured normal force instead,
//   dx_CoP/dTheta_y = +k_pitch / F_s,  dy_CoP/dTheta_x = -k_roll / F_s,
//   F_s = max(F_z, cop_force_floor_N),
// so the closed CoP loop has the designed rate a at any load (the floor keeps F_s > 0
// whatever the sensor says). The torsion row keeps eq. (15)'s k_f.
//
// Unmeasured CoP (hold_unmeasured_cop, finding 3): below the estimator's min_cop_force_N
// the CoP is not measured (the estimator holds the last one, e.g. from lift-off); the
// CoP rows and the torsion row (computed about that CoP) are then not integrated: their
// offsets are held until the CoP is measured again.
//
// Common-mode vertical force (dsp_common_mode_z, finding 2) couples the two feet and is
// applied by the Stabilizer through SoleAdmittanceAux. In double support the sum of the
// feet's vertical forces is set by gravity and the COM acceleration, not by the offsets:
// the mean p_c of the two z offsets has no force to settle it, and the per-foot law
// integrates any bias of the measured sum into it without end. Leak: the mean of the
// z offsets also decays with time constant tau = common_mode_z_time_constant_s, a leaky
// integrator of the common-mode error e_c (bounded: p_c -> a tau e_c / k_z). Differential:
// in addition e_c is left out of both laws (each foot integrates half the difference of
// the F_z errors), so p_c just decays to zero.
//
// Control, eqs. (16)-(17): delta' = D^-1 S (mu^c - mu) with D^-1 = a J(F_z)^-1, S the mask
// of controlled rows, so that on the linear sole the controlled error decays as
// e' = -a e: e(t) = e0 exp(-a t), and by (1 - a dt) per tick in discrete time. DESIGN.md
// section 3: the paper's lambda_a = -200 with D^-1 = lambda_a J^-1 diverges; a > 0 is the
// decay rate. a dt = 1 (a = 200 /s at 200 Hz) is deadbeat on the ideal sole but a force
// response one tick late turns it into e_{k+1} = e_k - a dt e_{k-1}, marginally stable
// (|z| = sqrt(a dt) = 1); a dt = 1/4 is the largest gain for which that loop is still
// not oscillatory (double root z = 1/2). Hence the default a = 50 /s at 200 Hz.
//
// The swing foot is not force controlled (paper V, last paragraph): its offset returns
// to zero with time constant swing_return_time_s, ignoring mu. Offsets and their rates
// are clamped per component (position/angle limits, position/angle rate limits).
//
// Real time: init() validates and may throw; update() and the setters never allocate,
// throw or block. A non-finite input holds the offset (zero rate) and is flagged.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace softwalk {

using SoleWrench6d = Eigen::Matrix<double, 6, 1>;  ///< mu, eq. (13)
using SoleOffset6d = Eigen::Matrix<double, 6, 1>;  ///< delta, eq. (13)
using SoleMatrix6d = Eigen::Matrix<double, 6, 6>;

/// Row indices of mu and delta.
struct SoleRow {
  static constexpr int kForceX = 0, kForceY = 1, kForceZ = 2;
  static constexpr int kCopX = 3, kCopY = 4, kTorsionZ = 5;
  static constexpr int kPosX = 0, kPosY = 1, kPosZ = 2;
  static constexpr int kRotX = 3, kRotY = 4, kRotZ = 5;
};

enum class SoleContactPhase : uint8_t {
  Swing = 0,          ///< not in contact: offset returns to zero
  SingleSupport = 1,  ///< the only support foot: k_f fixed
  DoubleSupport = 2,  ///< one of two support feet: k_f = F_z / F_z0, saturated
};

enum class SoleAdmittanceStatus : uint8_t {
  Ok = 0,
  InvalidInput,  ///< a non-finite mu^c or mu: offset held
  InvalidParameter,
  NotInitialised,
};
const char* toString(SoleAdmittanceStatus status);

/// Stiffnesses of one sole at mu0.
struct SoleStiffness {
  double shear_N_per_m = 0.0;
  double vertical_N_per_m = 0.0;
  double roll_Nm_per_rad = 0.0;     ///< about the sole x axis
  double pitch_Nm_per_rad = 0.0;    ///< about the sole y axis
  double torsion_Nm_per_rad = 0.0;  ///< about the sole z axis
};

/// A homogeneous elastic block (DESIGN.md section 3): length along x, width along y.
struct SoleElasticBlock {
  double young_modulus_Pa = 0.32e6;  ///< paper VI foam
  double poisson_ratio = 0.31;       ///< paper VI foam
  double length_m = 0.224;           ///< HRP-4 sole, 2 x 0.112
  double width_m = 0.13;             ///< HRP-4 sole, 2 x 0.065
  double thickness_m = 0.03;         ///< our choice (DESIGN.md example)
};

/// k_z = E A / h, k_x = k_y = G A / h, k_roll = E l w^3 / (12 h), k_pitch = E w l^3 / (12 h),
/// k_torsion = G (l w^3 + w l^3) / (12 h), with A = l w, G = E / (2 (1 + nu)).
/// Throws std::invalid_argument on non-positive dimensions or moduli, nu outside (-1, 0.5).
SoleStiffness soleStiffnessFromElasticBlock(const SoleElasticBlock& block);

/// J(mu0) of the header comment, from five stiffnesses and F_z0.
SoleMatrix6d soleStiffnessMatrix(const SoleStiffness& stiffness, double nominal_force_z_N);

enum class SoleStiffnessSource : uint8_t { ElasticBlock = 0, Identified = 1 };

/// What double support does with the common mode of the two feet's vertical rows.
enum class SoleCommonModeZ : uint8_t {
  PerFoot = 0,       ///< the paper: each foot integrates its own F_z error
  Leak = 1,          ///< per foot, and the mean z offset decays with tau
  Differential = 2,  ///< only the differential F_z error; the mean z offset decays with tau
};

struct SoleAdmittanceConfig {
  SoleStiffnessSource stiffness_source = SoleStiffnessSource::ElasticBlock;
  SoleElasticBlock elastic;
  SoleStiffness identified;  ///< used when stiffness_source == Identified
  /// F_z0 of eq. (15) [N]: paper VI uses half the robot weight, M g / 2.
  double nominal_force_z_N = 0.5 * 39.0 * 9.81;
  double kf_double_support_min = 0.5;  ///< paper VI
  double kf_double_support_max = 1.5;  ///< paper VI
  double kf_single_support = 0.9;      ///< paper VI
  double decay_rate_per_s = 50.0;      ///< a of D^-1 = a J^-1 (see header comment)
  double max_position_offset_m = 0.03;
  double max_angle_offset_rad = 0.2;
  double max_position_rate_m_per_s = 0.1;
  double max_angle_rate_rad_per_s = 1.0;
  double swing_return_time_s = 0.1;  ///< time constant of the swing foot's return to 0
  /// Controlled rows of mu. Shear rows off (a position-controlled robot should not
  /// servo horizontal force on a soft sole), torsion off.
  std::array<bool, 6> controlled_rows{{false, false, true, true, true, false}};
  double dt_s = 0.005;
  /// CoP rows of J on the measured normal force, floored (header comment); false: eq. (15).
  bool load_scheduled_cop = true;
  double cop_force_floor_N = 15.0;  ///< F_s floor of the load-scheduled CoP rows [N]
  /// CoP and torsion rows held while the foot's CoP is not measured (header comment).
  bool hold_unmeasured_cop = true;
  /// Used by the Stabilizer, double support only (header comment).
  SoleCommonModeZ dsp_common_mode_z = SoleCommonModeZ::Leak;  // measured: mass +10 % falls with per_foot (docs/admittance.md)
  double common_mode_z_time_constant_s = 0.2;  ///< tau [s]
};

/// What update() needs beyond the two wrenches. The defaults are the per-foot law.
struct SoleAdmittanceAux {
  bool cop_valid = true;  ///< the estimator measured this foot's CoP this tick
  /// Subtracted from the F_z error mu^c_z - mu_z before the law (the common mode) [N].
  double force_z_error_common_N = 0.0;
  /// Added to the z rate before the rate limit (the common-mode decay) [m/s].
  double position_z_rate_m_per_s = 0.0;
};

struct SoleAdmittanceOutput {
  SoleOffset6d offset_sole = SoleOffset6d::Zero();  ///< delta after limits [m, rad]
  SoleOffset6d rate_sole = SoleOffset6d::Zero();    ///< delta' applied this tick [m/s, rad/s]
  /// Scale of J's CoP rows against J(mu0) this tick: k_f of eq. (15), or F_z0 / F_s when
  /// load scheduled.
  double stiffness_factor = 1.0;
  bool cop_rows_held = false;   ///< the CoP was not measured: CoP and torsion rows held
  bool rate_limited = false;    ///< a component of delta' was clamped
  bool offset_limited = false;  ///< a component of delta was clamped
  SoleAdmittanceStatus status = SoleAdmittanceStatus::NotInitialised;
};

/// One foot. The controller owns two.
class SoleAdmittance {
 public:
  /// Validates `config` (std::invalid_argument naming the field), builds J(mu0) and its
  /// inverse. Offsets start at zero.
  void init(const SoleAdmittanceConfig& config);

  /// One tick: mu_ref = mu^c from the force distribution, mu_meas from the ankle F/T
  /// sensor, both in the sole frame (ground on foot). Ignored in Swing.
  SoleAdmittanceOutput update(SoleContactPhase phase, const SoleWrench6d& mu_ref,
                              const SoleWrench6d& mu_meas) noexcept;
  /// The same with the CoP validity and the common-mode terms of SoleAdmittanceAux.
  SoleAdmittanceOutput update(SoleContactPhase phase, const SoleWrench6d& mu_ref,
                              const SoleWrench6d& mu_meas, const SoleAdmittanceAux& aux) noexcept;

  /// k_f of eq. (15) for this phase and vertical force (Swing: 1, unused).
  double stiffnessFactor(SoleContactPhase phase, double force_z_N) const noexcept;
  /// J(F_z) of eq. (15) for a given k_f.
  SoleMatrix6d stiffnessMatrix(double stiffness_factor) const noexcept;

  SoleAdmittanceStatus setDecayRate(double decay_rate_per_s) noexcept;
  SoleAdmittanceStatus setControlledRows(const std::array<bool, 6>& rows) noexcept;
  /// Zero offset.
  void reset() noexcept;
  /// Start from a given offset (e.g. after a controller switch); clamped to the limits.
  void setOffset(const SoleOffset6d& offset_sole) noexcept;

  bool initialised() const { return initialised_; }
  const SoleMatrix6d& nominalStiffness() const { return stiffness_nominal_; }
  const SoleOffset6d& offset() const { return offset_; }
  double decayRate() const { return decay_rate_per_s_; }
  const SoleAdmittanceConfig& config() const { return config_; }

 private:
  void clampOffset(SoleOffset6d& offset, bool& limited) const noexcept;

  // Constant after init.
  bool initialised_ = false;
  SoleAdmittanceConfig config_;
  SoleMatrix6d stiffness_nominal_ = SoleMatrix6d::Zero();      ///< J(mu0)
  SoleMatrix6d stiffness_nominal_inv_ = SoleMatrix6d::Zero();  ///< J(mu0)^-1
  double swing_decay_per_tick_ = 0.0;                          ///< exp(-dt / tau)

  // Run-time parameters and state.
  double decay_rate_per_s_ = 50.0;
  Eigen::Matrix<double, 6, 1> mask_ = Eigen::Matrix<double, 6, 1>::Zero();
  SoleOffset6d offset_ = SoleOffset6d::Zero();
};

}  // namespace softwalk
