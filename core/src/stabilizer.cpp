#include "softwalk/stabilizer.hpp"

#include <cmath>
#include <stdexcept>

namespace softwalk {

SoleContactPhase soleContactPhase(StancePhase phase, Side side) {
  if (phase == StancePhase::DoubleSupport) return SoleContactPhase::DoubleSupport;
  return phase == singleSupport(side) ? SoleContactPhase::SingleSupport : SoleContactPhase::Swing;
}

SoleWrench6d soleWrenchFromWorld(const Eigen::Vector3d& force_world,
                                 const Eigen::Vector2d& cop_sole, double yaw_rad) {
  // A flat sole differs from the world by its yaw only: rotate the force into it.
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  SoleWrench6d mu;
  mu(SoleRow::kForceX) = c * force_world.x() + s * force_world.y();
  mu(SoleRow::kForceY) = -s * force_world.x() + c * force_world.y();
  mu(SoleRow::kForceZ) = force_world.z();
  mu(SoleRow::kCopX) = cop_sole.x();
  mu(SoleRow::kCopY) = cop_sole.y();
  mu(SoleRow::kTorsionZ) = 0.0;
  return mu;
}

void Stabilizer::init(const StabilizerConfig& config) {
  if (!(config.mass_kg > 0.0) || !std::isfinite(config.mass_kg)) {
    throw std::invalid_argument("stabilizer: mass_kg must be positive and finite");
  }
  zmp_com_.init(config.zmp_com);
  distributor_.init(config.distribution);
  for (auto& a : admittance_) a.init(config.admittance);
  config_ = config;
  common_mode_z_rate_gain_ =
      (std::exp(-config.admittance.dt_s / config.admittance.common_mode_z_time_constant_s) - 1.0) /
      config.admittance.dt_s;
  last_distribution_ = DistributionOutput{};
  initialised_ = true;
}

void Stabilizer::reset() noexcept {
  zmp_com_.reset();
  for (auto& a : admittance_) a.reset();
}

void Stabilizer::update(const StabilizerInput& in, StabilizerOutput& out,
                        StabilizerTelemetry& tel) noexcept {
  tel.phase = in.phase;
  tel.desired = in.desired;
  tel.measured = in.measured;
  if (!initialised_) {
    out.ok = false;
    tel.zmp_com_status = ZmpComStatus::NotInitialised;
    return;
  }

  // III: whole-body control ZMP.
  const ZmpComResult zc = zmp_com_.update(in.desired, in.measured);
  tel.zmp_com_status = zc.status;
  tel.zmp_control_world = zc.zmp_control_world;
  tel.com_error = zmp_com_.comError();
  tel.integral = zmp_com_.integral();

  // IV: project into the support area and split into per-foot forces and CoPs. Eq. (11)
  // uses w^2 = g / z_c of the tracker's current COM height.
  DistributionInput din;
  din.phase = in.phase;
  din.feet = in.feet;
  din.zmp_control_world = zc.zmp_control_world;
  din.com_pos_world = in.com_pos_world;
  din.omega_sq = config_.distribution.gravity_mps2 / zmp_com_.comHeight();
  din.mass_kg = config_.mass_kg;
  const DistributionOutput dist = distributor_.distribute(din, last_distribution_);
  if (!dist.degenerate()) last_distribution_ = dist;
  tel.zmp_feasible_world = dist.zmp_feasible_world;
  tel.force_world = dist.force_world;
  tel.distribution_flags = dist.flags;

  // V: per-foot admittance on mu = [F, CoP, torsion] in the sole frame.
  bool ok = zc.status == ZmpComStatus::Ok && !dist.degenerate();
  for (Side side : kSides) {
    const auto i = static_cast<size_t>(index(side));
    StabilizerFootTelemetry& ft = tel.feet[i];
    const FootDistribution& fd = dist.feet[i];
    ft.contact = soleContactPhase(in.phase, side);
    ft.force_ref_world = fd.force_world;
    ft.cop_ref_world = fd.cop_world;
    ft.weight_ratio = fd.weight_ratio;
    ft.mu_ref_sole = soleWrenchFromWorld(fd.force_world, fd.cop_sole, in.feet[i].yaw_rad);
    ft.mu_meas_sole = in.mu_measured_sole[i];
  }

  // Double support: the sum of the feet's vertical forces is M (g + z_com''), not
  // something the foot offsets can change, so a bias in the measured sum would integrate
  // into both z offsets without end. Leak: the mean p_c of the z offsets gets the rate
  // -(1 - exp(-dt / tau)) / dt p_c on top of the law. Differential: in addition the
  // common mode e_c = (e_L + e_R) / 2 of the F_z errors e_i = F_i^c - F_i is left out of
  // both laws (each foot integrates e_i - e_c, half the difference, which the offsets do
  // control: the differential error still decays at a), and p_c decays to zero.
  std::array<SoleAdmittanceAux, 2> aux{};
  for (size_t i = 0; i < 2; ++i) aux[i].cop_valid = in.cop_valid[i];
  tel.force_z_error_common_N = 0.0;
  tel.position_z_rate_common_m_per_s = 0.0;
  const SoleCommonModeZ common_mode = config_.admittance.dsp_common_mode_z;
  if (in.phase == StancePhase::DoubleSupport && common_mode != SoleCommonModeZ::PerFoot) {
    double error_sum = 0.0, offset_sum = 0.0;
    for (size_t i = 0; i < 2; ++i) {
      error_sum += tel.feet[i].mu_ref_sole[SoleRow::kForceZ] - tel.feet[i].mu_meas_sole[SoleRow::kForceZ];
      offset_sum += admittance_[i].offset()[SoleRow::kPosZ];
    }
    const double error_common = common_mode == SoleCommonModeZ::Differential ? 0.5 * error_sum : 0.0;
    const double rate_common = common_mode_z_rate_gain_ * 0.5 * offset_sum;
    // A non-finite measurement is caught by the admittance (offset held, status flagged).
    if (std::isfinite(error_common)) {
      for (auto& a : aux) {
        a.force_z_error_common_N = error_common;
        a.position_z_rate_m_per_s = rate_common;
      }
      tel.force_z_error_common_N = error_common;
      tel.position_z_rate_common_m_per_s = rate_common;
    }
  }

  for (Side side : kSides) {
    const auto i = static_cast<size_t>(index(side));
    StabilizerFootTelemetry& ft = tel.feet[i];
    const SoleAdmittanceOutput ao =
        admittance_[i].update(ft.contact, ft.mu_ref_sole, ft.mu_meas_sole, aux[i]);
    ft.cop_rows_held = ao.cop_rows_held;
    ft.stiffness_factor = ao.stiffness_factor;
    ft.offset_sole = ao.offset_sole;
    ft.rate_sole = ao.rate_sole;
    ft.status = ao.status;
    ft.offset_limited = ao.offset_limited;
    ft.rate_limited = ao.rate_limited;
    out.offset_sole[i] = ao.offset_sole;
    ok = ok && ao.status == SoleAdmittanceStatus::Ok;
  }
  out.ok = ok;
}

}  // namespace softwalk
