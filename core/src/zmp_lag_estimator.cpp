#include "softwalk/zmp_lag_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace softwalk {

const char* toString(ZmpLagSample sample) {
  switch (sample) {
    case ZmpLagSample::Used: return "used";
    case ZmpLagSample::Invalid: return "invalid";
    case ZmpLagSample::PoorExcitation: return "poor_excitation";
    case ZmpLagSample::NoPrevious: return "no_previous";
  }
  return "unknown";
}

bool ZmpLagEstimator::configure(const ZmpLagEstimatorConfig& c) noexcept {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!(finite(c.dt_s) && c.dt_s > 0.0)) return false;
  if (!(finite(c.forgetting) && c.forgetting > 0.0 && c.forgetting <= 1.0)) return false;
  if (!(finite(c.min_lag_s) && finite(c.max_lag_s) && c.min_lag_s > 0.0 && c.max_lag_s > c.min_lag_s)) return false;
  if (!(finite(c.initial_lag_s) && c.initial_lag_s >= c.min_lag_s && c.initial_lag_s <= c.max_lag_s)) return false;
  if (!(finite(c.initial_variance) && c.initial_variance > 0.0)) return false;
  if (!(finite(c.min_excitation_m) && c.min_excitation_m >= 0.0)) return false;
  if (!(finite(c.min_information_m2) && c.min_information_m2 >= 0.0)) return false;
  config_ = c;
  reset();
  return true;
}

void ZmpLagEstimator::reset() noexcept {
  a_ = std::exp(-config_.dt_s / config_.initial_lag_s);
  p_ = config_.initial_variance;
  information_ = 0.0;
  residual_m2_ = 0.0;
  lag_s_ = config_.initial_lag_s;
  have_prev_ = false;
}

void ZmpLagEstimator::setLagFromPole() noexcept {
  // a in (0, 1) maps to T_p = -dt / ln(a); outside, the bounds.
  const double a_min = std::exp(-config_.dt_s / config_.min_lag_s);
  const double a_max = std::exp(-config_.dt_s / config_.max_lag_s);
  const double a = std::clamp(a_, a_min, a_max);
  lag_s_ = std::clamp(-config_.dt_s / std::log(a), config_.min_lag_s, config_.max_lag_s);
}

ZmpLagSample ZmpLagEstimator::update(double p, double u, bool valid) noexcept {
  // The information fades every tick, used or not: a long stand makes the estimate
  // unconfident (frozen where it was) instead of keeping old evidence forever.
  information_ *= config_.forgetting;
  if (!valid || !std::isfinite(p) || !std::isfinite(u)) {
    have_prev_ = false;
    return ZmpLagSample::Invalid;
  }
  if (!have_prev_) {
    prev_p_ = p;
    prev_u_ = u;
    prev_model_ = p;
    have_prev_ = true;
    return ZmpLagSample::NoPrevious;
  }
  const double phi = prev_p_ - prev_u_;
  const double y = p - prev_u_;
  // The instrument: the same regressor on the model's own ZMP, run from the commands
  // alone, so measurement noise in phi does not bias a towards 0 (errors in variables:
  // 1 mm of noise on a 5 cm sway made T_p 15 % short).
  const double zeta = prev_model_ - prev_u_;
  const double a_model = std::exp(-config_.dt_s / lag_s_);  // the bounded estimate: a stable model
  const double model_next = a_model * prev_model_ + (1.0 - a_model) * prev_u_;
  prev_p_ = p;
  prev_u_ = u;
  prev_model_ = model_next;
  if (std::abs(phi) < config_.min_excitation_m) return ZmpLagSample::PoorExcitation;
  // Instrumental-variable RLS with forgetting: a += K e, K = P zeta / (lambda + phi P zeta).
  const double lambda = config_.forgetting;
  // An instrument of the other sign than the regressor (the model far off, or noise
  // dominating) would shrink P the wrong way: such a sample is not used.
  if (!(phi * zeta > 0.0)) return ZmpLagSample::PoorExcitation;
  const double denominator = lambda + phi * p_ * zeta;
  const double k = p_ * zeta / denominator;
  const double e = y - a_ * phi;  // prediction error before the update
  a_ += k * e;
  residual_m2_ = lambda * residual_m2_ + (1.0 - lambda) * e * e;
  p_ = (p_ - k * phi * p_) / lambda;
  // Without excitation the forgetting would blow P up; it only grows back to its prior.
  p_ = std::min(p_, config_.initial_variance);
  information_ += phi * phi;
  setLagFromPole();
  return ZmpLagSample::Used;
}

double ZmpLagEstimator::lag_standard_error_s() const noexcept {
  const double a = std::exp(-config_.dt_s / lag_s_);
  const double l = std::log(a);
  return config_.dt_s / (a * l * l) * std::sqrt(std::max(variance(), 0.0));
}

bool ZmpLagAdaptationConfig::valid() const noexcept {
  return std::isfinite(design_ratio_x) && design_ratio_x > 0.0 && std::isfinite(design_ratio_y) &&
         design_ratio_y > 0.0 && std::isfinite(min_lag_s) && min_lag_s > 0.0 &&
         std::isfinite(max_lag_s) && max_lag_s >= min_lag_s && std::isfinite(max_log_rate_per_s) &&
         max_log_rate_per_s > 0.0;
}

double adaptZmpLag(const ZmpLagAdaptationConfig& config, int axis, double current_s, double estimate_s,
                   bool confident, double dt_s) noexcept {
  if (!confident || !std::isfinite(estimate_s) || !(estimate_s > 0.0) || !(current_s > 0.0) ||
      !std::isfinite(current_s))
    return current_s;
  const double ratio = axis == 1 ? config.design_ratio_y : config.design_ratio_x;
  const double target = std::clamp(ratio * estimate_s, config.min_lag_s, config.max_lag_s);
  // Rate limit in ln T_p: the gains are affine in T_p, a relative bound treats a start at
  // 0.03 s and one at 1 s alike.
  const double max_step = config.max_log_rate_per_s * dt_s;
  const double step = std::clamp(std::log(target / current_s), -max_step, max_step);
  // A start outside the bounds comes in at the rate limit too, not in one jump.
  return current_s * std::exp(step);
}

}  // namespace softwalk
