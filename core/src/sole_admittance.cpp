#include "softwalk/sole_admittance.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace softwalk {

namespace {

bool finitePositive(double value) { return std::isfinite(value) && value > 0.0; }

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("SoleAdmittanceConfig: " + what);
}

}  // namespace

const char* toString(SoleAdmittanceStatus status) {
  switch (status) {
    case SoleAdmittanceStatus::Ok: return "ok";
    case SoleAdmittanceStatus::InvalidInput: return "invalid input";
    case SoleAdmittanceStatus::InvalidParameter: return "invalid parameter";
    case SoleAdmittanceStatus::NotInitialised: return "not initialised";
  }
  return "unknown";
}

SoleStiffness soleStiffnessFromElasticBlock(const SoleElasticBlock& b) {
  if (!finitePositive(b.young_modulus_Pa))
    throw std::invalid_argument("SoleElasticBlock: young_modulus_Pa must be finite and > 0");
  if (!std::isfinite(b.poisson_ratio) || b.poisson_ratio <= -1.0 || b.poisson_ratio >= 0.5)
    throw std::invalid_argument("SoleElasticBlock: poisson_ratio must be in (-1, 0.5)");
  if (!finitePositive(b.length_m) || !finitePositive(b.width_m) ||
      !finitePositive(b.thickness_m))
    throw std::invalid_argument(
        "SoleElasticBlock: length_m, width_m and thickness_m must be finite and > 0");
  const double E = b.young_modulus_Pa;
  const double G = E / (2.0 * (1.0 + b.poisson_ratio));
  const double l = b.length_m, w = b.width_m, h = b.thickness_m;
  const double area = l * w;
  SoleStiffness k;
  k.vertical_N_per_m = E * area / h;
  k.shear_N_per_m = G * area / h;
  // A Winkler layer of normal stiffness E / h per unit area: moment stiffness is
  // (E / h) times the second moment of the contact area about the axis.
  k.roll_Nm_per_rad = E * l * w * w * w / (12.0 * h);
  k.pitch_Nm_per_rad = E * w * l * l * l / (12.0 * h);
  k.torsion_Nm_per_rad = G * (l * w * w * w + w * l * l * l) / (12.0 * h);
  return k;
}

SoleMatrix6d soleStiffnessMatrix(const SoleStiffness& k, double nominal_force_z_N) {
  // Rows mu = [F_x, F_y, F_z, x_CoP, y_CoP, Gamma_z], columns delta = [P, Theta]; signs
  // and units in the header comment.
  SoleMatrix6d J = SoleMatrix6d::Zero();
  J(SoleRow::kForceX, SoleRow::kPosX) = -k.shear_N_per_m;
  J(SoleRow::kForceY, SoleRow::kPosY) = -k.shear_N_per_m;
  J(SoleRow::kForceZ, SoleRow::kPosZ) = -k.vertical_N_per_m;
  J(SoleRow::kCopX, SoleRow::kRotY) = k.pitch_Nm_per_rad / nominal_force_z_N;
  J(SoleRow::kCopY, SoleRow::kRotX) = -k.roll_Nm_per_rad / nominal_force_z_N;
  J(SoleRow::kTorsionZ, SoleRow::kRotZ) = -k.torsion_Nm_per_rad;
  return J;
}

void SoleAdmittance::init(const SoleAdmittanceConfig& c) {
  if (!finitePositive(c.dt_s)) fail("dt_s must be finite and > 0");
  if (!finitePositive(c.nominal_force_z_N)) fail("nominal_force_z_N must be finite and > 0");
  if (!finitePositive(c.kf_double_support_min) || !finitePositive(c.kf_double_support_max) ||
      c.kf_double_support_min > c.kf_double_support_max)
    fail("kf_double_support_min/max must be finite, > 0 and min <= max");
  if (!finitePositive(c.kf_single_support)) fail("kf_single_support must be finite and > 0");
  if (!finitePositive(c.decay_rate_per_s) || c.decay_rate_per_s * c.dt_s > 1.0)
    fail("decay_rate_per_s must be > 0 with decay_rate_per_s * dt_s <= 1 (1 is deadbeat)");
  if (!finitePositive(c.max_position_offset_m)) fail("max_position_offset_m must be > 0");
  if (!finitePositive(c.max_angle_offset_rad)) fail("max_angle_offset_rad must be > 0");
  if (!finitePositive(c.max_position_rate_m_per_s)) fail("max_position_rate_m_per_s must be > 0");
  if (!finitePositive(c.max_angle_rate_rad_per_s)) fail("max_angle_rate_rad_per_s must be > 0");
  if (!finitePositive(c.swing_return_time_s)) fail("swing_return_time_s must be > 0");
  if (!finitePositive(c.cop_force_floor_N)) fail("cop_force_floor_N must be finite and > 0");
  if (c.dsp_common_mode_z != SoleCommonModeZ::PerFoot && c.dsp_common_mode_z != SoleCommonModeZ::Leak &&
      c.dsp_common_mode_z != SoleCommonModeZ::Differential)
    fail("dsp_common_mode_z is not a known mode");
  if (!finitePositive(c.common_mode_z_time_constant_s))
    fail("common_mode_z_time_constant_s must be finite and > 0");

  SoleStiffness k;
  if (c.stiffness_source == SoleStiffnessSource::ElasticBlock) {
    k = soleStiffnessFromElasticBlock(c.elastic);
  } else if (c.stiffness_source == SoleStiffnessSource::Identified) {
    k = c.identified;
    if (!finitePositive(k.shear_N_per_m) || !finitePositive(k.vertical_N_per_m) ||
        !finitePositive(k.roll_Nm_per_rad) || !finitePositive(k.pitch_Nm_per_rad) ||
        !finitePositive(k.torsion_Nm_per_rad))
      fail("identified stiffnesses must all be finite and > 0");
  } else {
    fail("stiffness_source is not a known source");
  }

  config_ = c;
  stiffness_nominal_ = soleStiffnessMatrix(k, c.nominal_force_z_N);
  // J(mu0) is a signed permutation of a positive diagonal: invertible, and its inverse is
  // exact through LU.
  stiffness_nominal_inv_ = stiffness_nominal_.inverse();
  swing_decay_per_tick_ = std::exp(-c.dt_s / c.swing_return_time_s);
  decay_rate_per_s_ = c.decay_rate_per_s;
  for (int i = 0; i < 6; ++i) mask_[i] = c.controlled_rows[static_cast<size_t>(i)] ? 1.0 : 0.0;
  offset_.setZero();
  initialised_ = true;
}

double SoleAdmittance::stiffnessFactor(SoleContactPhase phase, double force_z_N) const noexcept {
  switch (phase) {
    case SoleContactPhase::SingleSupport: return config_.kf_single_support;
    case SoleContactPhase::DoubleSupport: {
      // Eq. (15), saturated as in paper VI. A non-finite force gives the lower bound.
      const double kf = force_z_N / config_.nominal_force_z_N;
      if (!std::isfinite(kf)) return config_.kf_double_support_min;
      return std::clamp(kf, config_.kf_double_support_min, config_.kf_double_support_max);
    }
    case SoleContactPhase::Swing: break;
  }
  return 1.0;
}

SoleMatrix6d SoleAdmittance::stiffnessMatrix(double kf) const noexcept {
  // Eq. (15): J(F_z) = J(mu0) diag(I, k_f I), the rotational columns scaled.
  SoleMatrix6d J = stiffness_nominal_;
  J.rightCols<3>() *= kf;
  return J;
}

SoleAdmittanceStatus SoleAdmittance::setDecayRate(double a) noexcept {
  if (!initialised_) return SoleAdmittanceStatus::NotInitialised;
  if (!finitePositive(a) || a * config_.dt_s > 1.0) return SoleAdmittanceStatus::InvalidParameter;
  decay_rate_per_s_ = a;
  return SoleAdmittanceStatus::Ok;
}

SoleAdmittanceStatus SoleAdmittance::setControlledRows(const std::array<bool, 6>& rows) noexcept {
  if (!initialised_) return SoleAdmittanceStatus::NotInitialised;
  for (int i = 0; i < 6; ++i) mask_[i] = rows[static_cast<size_t>(i)] ? 1.0 : 0.0;
  return SoleAdmittanceStatus::Ok;
}

void SoleAdmittance::reset() noexcept { offset_.setZero(); }

void SoleAdmittance::setOffset(const SoleOffset6d& offset_sole) noexcept {
  if (!offset_sole.allFinite()) return;
  offset_ = offset_sole;
  bool limited = false;
  clampOffset(offset_, limited);
}

void SoleAdmittance::clampOffset(SoleOffset6d& d, bool& limited) const noexcept {
  for (int i = 0; i < 6; ++i) {
    const double lim = i < 3 ? config_.max_position_offset_m : config_.max_angle_offset_rad;
    const double c = std::clamp(d[i], -lim, lim);
    if (c != d[i]) limited = true;
    d[i] = c;
  }
}

SoleAdmittanceOutput SoleAdmittance::update(SoleContactPhase phase, const SoleWrench6d& mu_ref,
                                            const SoleWrench6d& mu_meas) noexcept {
  return update(phase, mu_ref, mu_meas, SoleAdmittanceAux{});
}

SoleAdmittanceOutput SoleAdmittance::update(SoleContactPhase phase, const SoleWrench6d& mu_ref,
                                            const SoleWrench6d& mu_meas,
                                            const SoleAdmittanceAux& aux) noexcept {
  SoleAdmittanceOutput out;
  if (!initialised_) {
    out.status = SoleAdmittanceStatus::NotInitialised;
    return out;
  }
  const double dt = config_.dt_s;
  SoleOffset6d rate;
  if (phase == SoleContactPhase::Swing) {
    // Not force controlled: exact first-order return to the reference pose.
    rate = (swing_decay_per_tick_ - 1.0) / dt * offset_;
    out.stiffness_factor = 1.0;
  } else {
    if (!mu_ref.allFinite() || !mu_meas.allFinite() ||
        !std::isfinite(aux.force_z_error_common_N) || !std::isfinite(aux.position_z_rate_m_per_s)) {
      out.offset_sole = offset_;
      out.stiffness_factor = stiffnessFactor(phase, config_.nominal_force_z_N);
      out.status = SoleAdmittanceStatus::InvalidInput;
      return out;
    }
    const double force_z = mu_meas[SoleRow::kForceZ];
    const double kf = stiffnessFactor(phase, force_z);
    // Eqs. (16)-(17): delta' = a J(F_z)^-1 S (mu^c - mu), with
    // J(F_z)^-1 = diag(I, I / k_f) J(mu0)^-1 from eq. (15).
    SoleWrench6d error = mu_ref - mu_meas;
    error[SoleRow::kForceZ] -= aux.force_z_error_common_N;
    if (!aux.cop_valid && config_.hold_unmeasured_cop) {
      // The CoP (and the torsion about it) is the estimator's held value: not a measurement.
      error[SoleRow::kCopX] = 0.0;
      error[SoleRow::kCopY] = 0.0;
      error[SoleRow::kTorsionZ] = 0.0;
      out.cop_rows_held = true;
    }
    error = mask_.cwiseProduct(error);
    rate = decay_rate_per_s_ * (stiffness_nominal_inv_ * error);
    if (config_.load_scheduled_cop) {
      // CoP rows k / F_s instead of k_f k / F_z0: their inverse scales by F_s / F_z0. J(mu0)
      // maps the CoP rows to the roll/pitch columns only, so those two components carry them.
      const double force_s = std::max(force_z, config_.cop_force_floor_N);
      const double scale = force_s / config_.nominal_force_z_N;
      rate[SoleRow::kRotX] *= scale;
      rate[SoleRow::kRotY] *= scale;
      rate[SoleRow::kRotZ] /= kf;
      out.stiffness_factor = 1.0 / scale;
    } else {
      rate.tail<3>() /= kf;
      out.stiffness_factor = kf;
    }
    rate[SoleRow::kPosZ] += aux.position_z_rate_m_per_s;
  }
  for (int i = 0; i < 6; ++i) {
    const double lim = i < 3 ? config_.max_position_rate_m_per_s : config_.max_angle_rate_rad_per_s;
    const double c = std::clamp(rate[i], -lim, lim);
    if (c != rate[i]) out.rate_limited = true;
    rate[i] = c;
  }
  SoleOffset6d next = offset_ + dt * rate;
  clampOffset(next, out.offset_limited);
  // Report the rate actually applied, after the offset limits.
  out.rate_sole = (next - offset_) / dt;
  offset_ = next;
  out.offset_sole = offset_;
  out.status = SoleAdmittanceStatus::Ok;
  return out;
}

}  // namespace softwalk
