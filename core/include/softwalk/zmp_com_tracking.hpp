// ZMP-COM tracking by pole placement (paper section III), one axis model applied to the
// horizontal x and y axes of the world frame independently.
//
// Model, eqs. (2)-(4), per axis: state x = [x_com, xdot_com, x_zmp],
//   xdot = A x + B x_zmp^c,  A = [[0, 1, 0], [w^2, 0, -w^2], [0, 0, -1/T_p]],
//   B = [0, 0, 1/T_p]^T,     w^2 = g / z_c,
// the ZMP following the control ZMP through the first-order lag T_p of eq. (3).
//
// Integrator, eq. (5) with DESIGN.md section 3's sign: v' = x_com - x_com^d = C x - C x^d,
// so the augmented matrix of eq. (7) has +C as its last row (the paper prints -C).
// Controller, eq. (6): x_zmp^c = K_l x^d - K_r x - k_i v.
//
// Gains, section III-B closed form. The characteristic polynomial of Abar - Bbar Kbar is
//   s^4 + ((1 + k_r3)/T_p) s^3 - w^2 (1 + k_r2/T_p) s^2
//       - (w^2/T_p)(1 + k_r1 + k_r3) s - w^2 k_i / T_p
// (derived by eliminating x_zmp and v from the closed loop, and checked numerically against
// the eigenvalues in the tests). Matching it with prod (s - lambda_j) = s^4 - e1 s^3
// + e2 s^2 - e3 s + e4 (e_k the elementary symmetric polynomials of the poles) gives
//   k_r3 = -T_p e1 - 1,               k_r2 = -T_p (1 + e2 / w^2),
//   k_r1 = -k_r3 - 1 + T_p e3 / w^2,  k_i  = -T_p e4 / w^2,
// which is the paper's closed form. With the paper's -C row the constant term becomes
// +w^2 k_i / T_p, so the same k_i gives a negative constant term -e4 and hence a real root
// in the right half plane: the printed signs are inconsistent, DESIGN.md's are not. The
// static relation of III-B gives K_l = [k_r1, k_r2, 1 + k_r3].
//
// Anti-windup, paper VI: v is the integral of the COM error over the last `window_s`
// seconds only (400 ms in the paper). Note what this costs: a windowed integral of a
// constant error e is window * e, so a sliding window turns the integrator into extra
// proportional action at steady state; a constant model mismatch (e.g. a ZMP offset d) is
// reduced, to e_ss = d / (1 + k_r1 + k_r3 + k_i * window) instead of d / (1 + k_r1 + k_r3)
// without integrator, but not removed. `ZmpComAntiWindup::Clamp` is a plain integrator
// with |v| bounded, which does remove it as long as the bound is not reached.
//
// Sampling (measured in the tests, not in the paper): the gains are designed in continuous
// time and run at dt. For well separated poles the sampled loop keeps them to O(dt); the
// paper's clustered set (-4, -4, -3, -3.55) is ill-conditioned and moves by O(sqrt(dt)):
// at 200 Hz with a plain integrator the slowest mode decays at about -2.4 /s instead of -3,
// and with the 400 ms window the dominant modes become about -1.9 +- 4.0i /s (longer
// windows are slower still: about -0.67 /s at 1 s, -0.2 /s at 2 s).
//
// Real time: init() validates and sizes everything and may throw; update(), the setters
// and reset() never allocate, throw or block. Recomputing the gains is O(1); changing the
// window is O(window ticks), bounded by max_window_s / dt_s, done once.
#pragma once

#include <Eigen/Core>

#include <array>
#include <complex>
#include <cstdint>
#include <limits>
#include <vector>

namespace softwalk {

/// The four requested closed-loop poles [1/s]: real, repeated or complex-conjugate pairs.
using ZmpComPoles = std::array<std::complex<double>, 4>;

enum class ZmpComStatus : uint8_t {
  Ok = 0,
  InvalidMeasurement,  ///< non-finite measured state: output is the reference ZMP
  InvalidReference,    ///< non-finite reference: output is the measured or last ZMP
  InvalidParameter,    ///< a setter was refused; the previous value is kept
  NotInitialised,
};
const char* toString(ZmpComStatus status);

enum class ZmpComAntiWindup : uint8_t {
  SlidingWindow = 0,  ///< paper VI: integral over the last window_s only
  Clamp = 1,          ///< plain integral with |v| <= integral_limit_m_s
};

/// Gains of one axis (eq. 6). k_r* and k_l* are dimensionless except k_r2, k_l2 [s];
/// k_i [1/s].
struct ZmpComGains {
  double kr1 = 0.0, kr2 = 0.0, kr3 = 0.0, ki = 0.0;
  double kl1 = 0.0, kl2 = 0.0, kl3 = 0.0;
};

/// Closed-form gains of section III-B (with DESIGN.md's sign) for `poles`. Returns
/// InvalidParameter and leaves `gains` untouched if a pole is not finite, not strictly in
/// the left half plane, the set is not conjugate-symmetric, or z_c, T_p, g are not finite
/// and positive. O(1), no allocation.
ZmpComStatus computeZmpComGains(const ZmpComPoles& poles, double com_height_m, double zmp_lag_s,
                                double gravity_m_s2, ZmpComGains& gains) noexcept;

/// The paper's experimental poles (-4, -4, -3, -w) with w = sqrt(g / z_c) (section VI).
ZmpComPoles paperZmpComPoles(double com_height_m, double gravity_m_s2 = 9.81);

struct ZmpComTrackingConfig {
  ZmpComPoles poles = paperZmpComPoles(0.78);  ///< paper VI set for z_c = 0.78 m
  double com_height_m = 0.78;  ///< z_c, COM height above the ground [m]
  double zmp_lag_s = 0.11;     ///< T_p of eq. (3) [s], both axes at init
  ZmpComAntiWindup anti_windup = ZmpComAntiWindup::SlidingWindow;
  double window_s = 0.4;       ///< sliding integration window [s] (paper VI: 400 ms)
  double max_window_s = 2.0;   ///< largest window settable at run time; sizes the buffer
  /// Bound on |v| [m s], both modes (in SlidingWindow mode the value used by the control
  /// law is clamped, the window sum itself is kept exact).
  double integral_limit_m_s = std::numeric_limits<double>::infinity();
  double dt_s = 0.005;         ///< control period [s]
  double gravity_m_s2 = 9.81;
};

/// Horizontal LIPM state for both axes, in the world frame: components (x, y).
struct ZmpComState2d {
  Eigen::Vector2d com_pos_world = Eigen::Vector2d::Zero();  ///< [m]
  Eigen::Vector2d com_vel_world = Eigen::Vector2d::Zero();  ///< [m/s]
  Eigen::Vector2d zmp_pos_world = Eigen::Vector2d::Zero();  ///< [m]
};

struct ZmpComResult {
  Eigen::Vector2d zmp_control_world = Eigen::Vector2d::Zero();  ///< x_zmp^c, y_zmp^c [m]
  ZmpComStatus status = ZmpComStatus::NotInitialised;
};

class ZmpComTracker {
 public:
  static constexpr int kAxisX = 0;
  static constexpr int kAxisY = 1;

  /// Validates `config` (std::invalid_argument naming the field) and sizes the window
  /// buffer for max_window_s / dt_s ticks. Integrators start at zero.
  void init(const ZmpComTrackingConfig& config);

  /// One tick, both axes. A non-finite input never reaches the integrator.
  ZmpComResult update(const ZmpComState2d& desired, const ZmpComState2d& measured) noexcept;

  /// Run-time changes: O(1) (setWindow: O(window ticks)), no allocation. On
  /// InvalidParameter nothing changes. A change of gains is bumpless: the integrator state
  /// v is rescaled so that the integral term k_i v is the same before and after (online
  /// T_p adaptation changes the gains every tick).
  ZmpComStatus setPoles(const ZmpComPoles& poles) noexcept;
  ZmpComStatus setZmpLag(double zmp_lag_s) noexcept;            ///< both axes
  ZmpComStatus setZmpLag(int axis, double zmp_lag_s) noexcept;  ///< one axis (re-identified)
  ZmpComStatus setComHeight(double com_height_m) noexcept;
  /// Window in (0, max_window_s], rounded to whole ticks (at least one). The sum is
  /// recomputed over the new window from the stored increments.
  ZmpComStatus setWindow(double window_s) noexcept;
  ZmpComStatus setIntegralLimit(double integral_limit_m_s) noexcept;

  /// Clears the integrators and the window history.
  void reset() noexcept;

  bool initialised() const { return initialised_; }
  const ZmpComGains& gains(int axis) const { return gains_[axisIndex(axis)]; }
  const ZmpComPoles& poles() const { return poles_; }
  double zmpLag(int axis) const { return zmp_lag_s_[axisIndex(axis)]; }
  double comHeight() const { return com_height_m_; }
  /// Effective window [s] (a whole number of ticks) and its length in ticks.
  double window() const { return window_ticks_ * dt_s_; }
  int windowTicks() const { return window_ticks_; }
  int maxWindowTicks() const { return max_window_ticks_; }
  /// Integrator state v per axis [m s] as used by the last update (telemetry).
  const Eigen::Vector2d& integral() const { return integral_used_; }
  /// Last COM error x_com - x_com^d per axis [m] (telemetry).
  const Eigen::Vector2d& comError() const { return com_error_; }
  ZmpComStatus lastStatus() const { return last_status_; }
  /// Address of the window storage: constant from init on (lets tests show that
  /// run-time changes do not reallocate).
  const double* windowStorage() const { return increments_.data(); }

 private:
  static int axisIndex(int axis) { return axis == kAxisY ? 1 : 0; }
  void recomputeWindowSum() noexcept;
  void setGainsBumpless(int axis, const ZmpComGains& gains) noexcept;

  // Constant after init (the "model").
  bool initialised_ = false;
  double dt_s_ = 0.005;
  double gravity_m_s2_ = 9.81;
  int max_window_ticks_ = 0;
  ZmpComAntiWindup anti_windup_ = ZmpComAntiWindup::SlidingWindow;

  // Run-time parameters.
  ZmpComPoles poles_{};
  double com_height_m_ = 0.78;
  std::array<double, 2> zmp_lag_s_{{0.11, 0.11}};
  std::array<ZmpComGains, 2> gains_{};
  int window_ticks_ = 1;
  double integral_limit_m_s_ = std::numeric_limits<double>::infinity();

  // Workspace, sized at init. increments_ holds, per tick, dt * (x_com - x_com^d) for both
  // axes, interleaved [x0, y0, x1, y1, ...], as a ring of max_window_ticks_ entries.
  std::vector<double> increments_;
  int head_ = 0;                  ///< slot the next increment goes to
  Eigen::Vector2d window_sum_ = Eigen::Vector2d::Zero();   ///< running sum, O(1) update
  Eigen::Vector2d fresh_sum_ = Eigen::Vector2d::Zero();    ///< sum since the last refresh
  int fresh_count_ = 0;           ///< increments in fresh_sum_
  /// v = integral_scale_ * (the stored sums): the bumpless rescaling of a gain change.
  Eigen::Vector2d integral_scale_ = Eigen::Vector2d::Ones();
  Eigen::Vector2d integral_used_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d com_error_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d last_output_ = Eigen::Vector2d::Zero();
  ZmpComStatus last_status_ = ZmpComStatus::NotInitialised;
};

}  // namespace softwalk
