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
    const SoleAdmittanceOutput ao = admittance_[i].update(ft.contact, ft.mu_ref_sole, ft.mu_meas_sole);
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
