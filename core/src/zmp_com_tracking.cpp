#include "softwalk/zmp_com_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace softwalk {

namespace {

bool finitePositive(double value) { return std::isfinite(value) && value > 0.0; }

// Conjugate symmetry: every pole with a non-negligible imaginary part has a distinct
// partner equal to its conjugate. Tolerance relative to the pole magnitude.
bool conjugateSymmetric(const ZmpComPoles& poles) noexcept {
  constexpr double kRelTol = 1e-9;
  std::array<bool, 4> used{{false, false, false, false}};
  for (int i = 0; i < 4; ++i) {
    if (used[static_cast<size_t>(i)]) continue;
    const std::complex<double> p = poles[static_cast<size_t>(i)];
    const double tol = kRelTol * (1.0 + std::abs(p));
    if (std::abs(p.imag()) <= tol) {
      used[static_cast<size_t>(i)] = true;
      continue;
    }
    bool found = false;
    for (int j = i + 1; j < 4 && !found; ++j) {
      if (used[static_cast<size_t>(j)]) continue;
      if (std::abs(poles[static_cast<size_t>(j)] - std::conj(p)) <= tol) {
        used[static_cast<size_t>(i)] = used[static_cast<size_t>(j)] = true;
        found = true;
      }
    }
    if (!found) return false;
  }
  return true;
}

bool validPoles(const ZmpComPoles& poles) noexcept {
  for (const auto& p : poles)
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag()) || !(p.real() < 0.0)) return false;
  return conjugateSymmetric(poles);
}

int ticksFor(double window_s, double dt_s) {
  return std::max(1, static_cast<int>(std::lround(window_s / dt_s)));
}

}  // namespace

const char* toString(ZmpComStatus status) {
  switch (status) {
    case ZmpComStatus::Ok: return "ok";
    case ZmpComStatus::InvalidMeasurement: return "invalid measurement";
    case ZmpComStatus::InvalidReference: return "invalid reference";
    case ZmpComStatus::InvalidParameter: return "invalid parameter";
    case ZmpComStatus::NotInitialised: return "not initialised";
  }
  return "unknown";
}

ZmpComPoles paperZmpComPoles(double com_height_m, double gravity_m_s2) {
  const double omega = std::sqrt(gravity_m_s2 / com_height_m);
  return {{{-4.0, 0.0}, {-4.0, 0.0}, {-3.0, 0.0}, {-omega, 0.0}}};
}

ZmpComStatus computeZmpComGains(const ZmpComPoles& poles, double com_height_m, double zmp_lag_s,
                                double gravity_m_s2, ZmpComGains& gains) noexcept {
  if (!validPoles(poles) || !finitePositive(com_height_m) || !finitePositive(zmp_lag_s) ||
      !finitePositive(gravity_m_s2))
    return ZmpComStatus::InvalidParameter;

  // Elementary symmetric polynomials e1..e4 of the poles (real for a conjugate-symmetric
  // set; the imaginary rounding residue is dropped).
  std::complex<double> e1{0.0}, e2{0.0}, e3{0.0}, e4{1.0};
  for (int i = 0; i < 4; ++i) {
    const auto pi = poles[static_cast<size_t>(i)];
    e1 += pi;
    e4 *= pi;
    for (int j = i + 1; j < 4; ++j) {
      const auto pij = pi * poles[static_cast<size_t>(j)];
      e2 += pij;
      for (int k = j + 1; k < 4; ++k) e3 += pij * poles[static_cast<size_t>(k)];
    }
  }
  const double w2 = gravity_m_s2 / com_height_m;
  const double tp = zmp_lag_s;

  // Section III-B closed form (see the header for the characteristic polynomial).
  ZmpComGains g;
  g.kr3 = -tp * e1.real() - 1.0;
  g.kr2 = -tp * (1.0 + e2.real() / w2);
  g.kr1 = -g.kr3 - tp * (1.0 / tp - e3.real() / w2);
  g.ki = -tp * e4.real() / w2;
  // Static relation of III-B: zero steady-state error for a constant reference.
  g.kl1 = g.kr1;
  g.kl2 = g.kr2;
  g.kl3 = 1.0 + g.kr3;
  gains = g;
  return ZmpComStatus::Ok;
}

void ZmpComTracker::init(const ZmpComTrackingConfig& config) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("ZmpComTrackingConfig: " + what);
  };
  if (!finitePositive(config.dt_s)) fail("dt_s must be finite and > 0");
  if (!finitePositive(config.gravity_m_s2)) fail("gravity_m_s2 must be finite and > 0");
  if (!finitePositive(config.com_height_m)) fail("com_height_m must be finite and > 0");
  if (!finitePositive(config.zmp_lag_s)) fail("zmp_lag_s must be finite and > 0");
  if (!finitePositive(config.max_window_s)) fail("max_window_s must be finite and > 0");
  if (!finitePositive(config.window_s) || config.window_s > config.max_window_s)
    fail("window_s must be in (0, max_window_s]");
  if (config.max_window_s / config.dt_s > 1e6)
    fail("max_window_s / dt_s exceeds 1e6 ticks (window buffer too large)");
  if (std::isnan(config.integral_limit_m_s) || !(config.integral_limit_m_s > 0.0))
    fail("integral_limit_m_s must be > 0 (infinity for none)");
  if (config.anti_windup != ZmpComAntiWindup::SlidingWindow &&
      config.anti_windup != ZmpComAntiWindup::Clamp)
    fail("anti_windup is not a known mode");
  ZmpComGains g;
  if (computeZmpComGains(config.poles, config.com_height_m, config.zmp_lag_s,
                         config.gravity_m_s2, g) != ZmpComStatus::Ok)
    fail("poles must be finite, have negative real parts and come in conjugate pairs");

  dt_s_ = config.dt_s;
  gravity_m_s2_ = config.gravity_m_s2;
  anti_windup_ = config.anti_windup;
  max_window_ticks_ = ticksFor(config.max_window_s, config.dt_s);
  poles_ = config.poles;
  com_height_m_ = config.com_height_m;
  zmp_lag_s_ = {{config.zmp_lag_s, config.zmp_lag_s}};
  gains_ = {{g, g}};
  window_ticks_ = std::min(ticksFor(config.window_s, config.dt_s), max_window_ticks_);
  integral_limit_m_s_ = config.integral_limit_m_s;
  increments_.assign(static_cast<size_t>(2 * max_window_ticks_), 0.0);
  initialised_ = true;
  reset();
}

void ZmpComTracker::reset() noexcept {
  std::fill(increments_.begin(), increments_.end(), 0.0);
  head_ = 0;
  window_sum_.setZero();
  fresh_sum_.setZero();
  fresh_count_ = 0;
  integral_scale_.setOnes();
  integral_used_.setZero();
  com_error_.setZero();
  last_output_.setZero();
  last_status_ = initialised_ ? ZmpComStatus::Ok : ZmpComStatus::NotInitialised;
}

ZmpComStatus ZmpComTracker::setPoles(const ZmpComPoles& poles) noexcept {
  if (!initialised_) return ZmpComStatus::NotInitialised;
  std::array<ZmpComGains, 2> g;
  for (int a = 0; a < 2; ++a)
    if (computeZmpComGains(poles, com_height_m_, zmp_lag_s_[static_cast<size_t>(a)],
                           gravity_m_s2_, g[static_cast<size_t>(a)]) != ZmpComStatus::Ok)
      return ZmpComStatus::InvalidParameter;
  poles_ = poles;
  setGainsBumpless(0, g[0]);
  setGainsBumpless(1, g[1]);
  return ZmpComStatus::Ok;
}

ZmpComStatus ZmpComTracker::setZmpLag(int axis, double zmp_lag_s) noexcept {
  if (!initialised_) return ZmpComStatus::NotInitialised;
  if (axis != kAxisX && axis != kAxisY) return ZmpComStatus::InvalidParameter;
  ZmpComGains g;
  if (computeZmpComGains(poles_, com_height_m_, zmp_lag_s, gravity_m_s2_, g) != ZmpComStatus::Ok)
    return ZmpComStatus::InvalidParameter;
  zmp_lag_s_[static_cast<size_t>(axis)] = zmp_lag_s;
  setGainsBumpless(axis, g);
  return ZmpComStatus::Ok;
}

ZmpComStatus ZmpComTracker::setZmpLag(double zmp_lag_s) noexcept {
  if (!initialised_) return ZmpComStatus::NotInitialised;
  ZmpComGains g;
  if (computeZmpComGains(poles_, com_height_m_, zmp_lag_s, gravity_m_s2_, g) != ZmpComStatus::Ok)
    return ZmpComStatus::InvalidParameter;
  zmp_lag_s_ = {{zmp_lag_s, zmp_lag_s}};
  setGainsBumpless(kAxisX, g);
  setGainsBumpless(kAxisY, g);
  return ZmpComStatus::Ok;
}

ZmpComStatus ZmpComTracker::setComHeight(double com_height_m) noexcept {
  if (!initialised_) return ZmpComStatus::NotInitialised;
  std::array<ZmpComGains, 2> g;
  for (int a = 0; a < 2; ++a)
    if (computeZmpComGains(poles_, com_height_m, zmp_lag_s_[static_cast<size_t>(a)],
                           gravity_m_s2_, g[static_cast<size_t>(a)]) != ZmpComStatus::Ok)
      return ZmpComStatus::InvalidParameter;
  com_height_m_ = com_height_m;
  setGainsBumpless(0, g[0]);
  setGainsBumpless(1, g[1]);
  return ZmpComStatus::Ok;
}

void ZmpComTracker::setGainsBumpless(int axis, const ZmpComGains& gains) noexcept {
  // Bumpless transfer: the integral term k_i v of eq. (6) keeps its value across the
  // change. v is stored divided by a per-axis scale (the window's increments, its sums),
  // so rescaling v is one multiplication, not a pass over the window.
  const auto a = static_cast<size_t>(axisIndex(axis));
  const double ki_old = gains_[a].ki;
  if (ki_old != 0.0 && gains.ki != 0.0) integral_scale_[static_cast<Eigen::Index>(a)] *= ki_old / gains.ki;
  gains_[a] = gains;
}

ZmpComStatus ZmpComTracker::setWindow(double window_s) noexcept {
  if (!initialised_) return ZmpComStatus::NotInitialised;
  if (!finitePositive(window_s)) return ZmpComStatus::InvalidParameter;
  const int ticks = ticksFor(window_s, dt_s_);
  if (ticks > max_window_ticks_) return ZmpComStatus::InvalidParameter;
  if (ticks != window_ticks_) {
    window_ticks_ = ticks;
    recomputeWindowSum();
  }
  return ZmpComStatus::Ok;
}

ZmpComStatus ZmpComTracker::setIntegralLimit(double integral_limit_m_s) noexcept {
  if (!initialised_) return ZmpComStatus::NotInitialised;
  if (std::isnan(integral_limit_m_s) || !(integral_limit_m_s > 0.0))
    return ZmpComStatus::InvalidParameter;
  integral_limit_m_s_ = integral_limit_m_s;
  return ZmpComStatus::Ok;
}

void ZmpComTracker::recomputeWindowSum() noexcept {
  // Sum of the window_ticks_ most recent increments, which sit just before head_.
  window_sum_.setZero();
  for (int k = 1; k <= window_ticks_; ++k) {
    const int slot = (head_ - k + max_window_ticks_) % max_window_ticks_;
    window_sum_.x() += increments_[static_cast<size_t>(2 * slot)];
    window_sum_.y() += increments_[static_cast<size_t>(2 * slot + 1)];
  }
  fresh_sum_.setZero();
  fresh_count_ = 0;
}

ZmpComResult ZmpComTracker::update(const ZmpComState2d& desired,
                                   const ZmpComState2d& measured) noexcept {
  ZmpComResult result;
  if (!initialised_) {
    result.status = ZmpComStatus::NotInitialised;
    return result;
  }
  const bool desired_ok = desired.com_pos_world.allFinite() &&
                          desired.com_vel_world.allFinite() && desired.zmp_pos_world.allFinite();
  const bool measured_ok = measured.com_pos_world.allFinite() &&
                           measured.com_vel_world.allFinite() &&
                           measured.zmp_pos_world.allFinite();
  if (!desired_ok) {
    // Nothing to track: keep the ZMP where it is (no change in the contact forces) or,
    // failing that, where it was last commanded.
    if (measured.zmp_pos_world.allFinite())
      result.zmp_control_world = measured.zmp_pos_world;
    else
      result.zmp_control_world = last_output_;
    result.status = ZmpComStatus::InvalidReference;
    last_status_ = result.status;
    return result;
  }
  if (!measured_ok) {
    // Open loop on the reference ZMP; the integrator is left untouched.
    result.zmp_control_world = desired.zmp_pos_world;
    result.status = ZmpComStatus::InvalidMeasurement;
    last_status_ = result.status;
    return result;
  }

  // Integrator, eq. (5) with v' = x_com - x_com^d (DESIGN.md section 3), rectangle rule:
  // the increment of this tick is included in the v used by this tick.
  com_error_ = measured.com_pos_world - desired.com_pos_world;
  // Stored in units of v / integral_scale_ (setGainsBumpless); exactly v while no gain
  // has changed (the scale is 1).
  const Eigen::Vector2d increment = (dt_s_ * com_error_).cwiseQuotient(integral_scale_);
  Eigen::Vector2d v;
  if (anti_windup_ == ZmpComAntiWindup::SlidingWindow) {
    // The increment written window_ticks_ ticks ago leaves the window now. When the window
    // is the whole ring it is the slot about to be overwritten, read before writing.
    const int leaving = (head_ - window_ticks_ + max_window_ticks_) % max_window_ticks_;
    const double* old = &increments_[static_cast<size_t>(2 * leaving)];
    window_sum_.x() += increment.x() - old[0];
    window_sum_.y() += increment.y() - old[1];
    increments_[static_cast<size_t>(2 * head_)] = increment.x();
    increments_[static_cast<size_t>(2 * head_ + 1)] = increment.y();
    head_ = (head_ + 1) % max_window_ticks_;
    // Drift guard: after window_ticks_ ticks the window holds exactly the increments
    // summed afresh since the last refresh, so the add-and-subtract rounding of the
    // running sum is discarded every window, in O(1) per tick.
    fresh_sum_ += increment;
    if (++fresh_count_ >= window_ticks_) {
      window_sum_ = fresh_sum_;
      fresh_sum_.setZero();
      fresh_count_ = 0;
    }
    v = window_sum_.cwiseProduct(integral_scale_);
  } else {
    window_sum_ += increment;
    v = window_sum_.cwiseProduct(integral_scale_);
  }
  // The bound applies to the value the law uses; in Clamp mode it is also the state.
  const double lim = integral_limit_m_s_;
  v = v.cwiseMax(-lim).cwiseMin(lim);
  if (anti_windup_ == ZmpComAntiWindup::Clamp) window_sum_ = v.cwiseQuotient(integral_scale_);
  integral_used_ = v;

  // Control law, eq. (6): x_zmp^c = K_l x^d - K_r x - k_i v, per axis.
  for (int a = 0; a < 2; ++a) {
    const ZmpComGains& g = gains_[static_cast<size_t>(a)];
    result.zmp_control_world[a] =
        g.kl1 * desired.com_pos_world[a] + g.kl2 * desired.com_vel_world[a] +
        g.kl3 * desired.zmp_pos_world[a] - g.kr1 * measured.com_pos_world[a] -
        g.kr2 * measured.com_vel_world[a] - g.kr3 * measured.zmp_pos_world[a] - g.ki * v[a];
  }
  last_output_ = result.zmp_control_world;
  result.status = ZmpComStatus::Ok;
  last_status_ = result.status;
  return result;
}

}  // namespace softwalk
