// The paper's three control layers chained for one tick (Fig. 2):
//
//   ZMP-COM tracking (III)        reference + measured LIPM state -> control ZMP P_zmp^c
//   ZMP-force distribution (IV)   P_zmp^c -> feasible ZMP, per-foot force F_i^c and CoP
//   sole admittance (V)           per foot mu_i^c vs measured mu_i -> foot offsets delta_i
//
// update() is real-time: no allocation, no exceptions; it fills, in place, a telemetry
// record of every reference, measurement and output of the three layers.
#pragma once

#include "softwalk/force_distribution.hpp"
#include "softwalk/sole_admittance.hpp"
#include "softwalk/stance.hpp"
#include "softwalk/zmp_com_tracking.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace softwalk {

struct StabilizerConfig {
  ZmpComTrackingConfig zmp_com;
  ForceDistributionConfig distribution;
  SoleAdmittanceConfig admittance;  ///< the same for both feet
  double mass_kg = 38.0;            ///< M of eq. (11)
};

/// Everything the chain reads in one tick. Feet are the sole frames' ground projections.
struct StabilizerInput {
  StancePhase phase = StancePhase::DoubleSupport;
  ZmpComState2d desired;   ///< WPG: COM position/velocity and the model-consistent ZMP
  ZmpComState2d measured;  ///< estimator: COM position/velocity and the measured ZMP
  Eigen::Vector3d com_pos_world = Eigen::Vector3d::Zero();  ///< measured COM, for eq. (11)
  std::array<FootContact, 2> feet{};                         ///< indexed by index(Side)
  /// Measured mu_i (eq. 13) in each sole frame: ground-on-foot force, CoP, torsion.
  std::array<SoleWrench6d, 2> mu_measured_sole{SoleWrench6d::Zero(), SoleWrench6d::Zero()};
  /// The estimator measured each foot's CoP this tick (its cop_valid); else the CoP in
  /// mu_measured_sole is a held value and the admittance does not integrate its rows.
  std::array<bool, 2> cop_valid{{true, true}};
};

/// Per-foot part of the telemetry record.
struct StabilizerFootTelemetry {
  SoleContactPhase contact = SoleContactPhase::Swing;
  Eigen::Vector3d force_ref_world = Eigen::Vector3d::Zero();  ///< F_i^c [N]
  Eigen::Vector2d cop_ref_world = Eigen::Vector2d::Zero();    ///< P_CoP_i^c [m]
  SoleWrench6d mu_ref_sole = SoleWrench6d::Zero();            ///< mu_i^c, sole frame
  SoleWrench6d mu_meas_sole = SoleWrench6d::Zero();           ///< mu_i, sole frame
  double weight_ratio = 0.0;                                  ///< F_i^z / F^z
  double stiffness_factor = 1.0;  ///< CoP-row scale of J: k_f of eq. (15) or F_z0 / F_s
  SoleOffset6d offset_sole = SoleOffset6d::Zero();            ///< delta_i [m, rad]
  SoleOffset6d rate_sole = SoleOffset6d::Zero();              ///< delta_i' [m/s, rad/s]
  SoleAdmittanceStatus status = SoleAdmittanceStatus::NotInitialised;
  bool offset_limited = false;
  bool rate_limited = false;
  bool cop_rows_held = false;  ///< CoP not measured: CoP and torsion rows held
};

/// Every reference, measurement and output of the three layers for one tick.
struct StabilizerTelemetry {
  StancePhase phase = StancePhase::DoubleSupport;
  ZmpComState2d desired;
  ZmpComState2d measured;
  Eigen::Vector2d com_error = Eigen::Vector2d::Zero();        ///< x_com - x_com^d [m]
  Eigen::Vector2d integral = Eigen::Vector2d::Zero();         ///< v, per axis [m s]
  Eigen::Vector2d zmp_control_world = Eigen::Vector2d::Zero();   ///< P_zmp^c [m]
  Eigen::Vector2d zmp_feasible_world = Eigen::Vector2d::Zero();  ///< P_zmp^s [m]
  Eigen::Vector3d force_world = Eigen::Vector3d::Zero();         ///< F of eq. (11) [N]
  ZmpComStatus zmp_com_status = ZmpComStatus::NotInitialised;
  std::uint32_t distribution_flags = 0;  ///< DistributionFlag bits
  /// Double support with dsp_common_mode_z leak or differential: the common-mode F_z
  /// error left out of both feet's law (differential only) [N] and the common-mode z rate
  /// applied to both [m/s]; 0 otherwise.
  double force_z_error_common_N = 0.0;
  double position_z_rate_common_m_per_s = 0.0;
  std::array<StabilizerFootTelemetry, 2> feet{};
};

/// What the whole-body kinematics applies: each sole's offset in its own frame.
struct StabilizerOutput {
  std::array<SoleOffset6d, 2> offset_sole{SoleOffset6d::Zero(), SoleOffset6d::Zero()};
  bool ok = false;  ///< false: an input was unusable and a layer held its last output
};

class Stabilizer {
 public:
  /// Validates and builds the three layers (std::invalid_argument naming the field).
  void init(const StabilizerConfig& config);
  /// Clears the integrator and the foot offsets (e.g. when the stabilizer is enabled).
  void reset() noexcept;

  void update(const StabilizerInput& in, StabilizerOutput& out,
              StabilizerTelemetry& telemetry) noexcept;

  ZmpComTracker& zmpCom() { return zmp_com_; }
  const ZmpComTracker& zmpCom() const { return zmp_com_; }
  SoleAdmittance& admittance(Side side) { return admittance_[static_cast<size_t>(index(side))]; }
  const ForceDistributor& distributor() const { return distributor_; }
  const StabilizerConfig& config() const { return config_; }

 private:
  StabilizerConfig config_;
  ZmpComTracker zmp_com_;
  ForceDistributor distributor_;
  std::array<SoleAdmittance, 2> admittance_{};
  DistributionOutput last_distribution_{};
  double common_mode_z_rate_gain_ = 0.0;  ///< (exp(-dt / tau) - 1) / dt [1/s]
  bool initialised_ = false;
};

/// The contact phase of one foot in a stance phase.
SoleContactPhase soleContactPhase(StancePhase phase, Side side);

/// mu of eq. (13) in the sole frame from a force in world and a CoP in the sole frame,
/// for a flat foot of yaw `yaw_rad` (torsion set to zero: the distribution asks none).
SoleWrench6d soleWrenchFromWorld(const Eigen::Vector3d& force_world,
                                 const Eigen::Vector2d& cop_sole, double yaw_rad);

}  // namespace softwalk
