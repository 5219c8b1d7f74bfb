// Online estimate of the lag between the ZMP the stabilizer asks for and the ZMP it
// measures, per horizontal axis (the paper's future work, section VII; issue 15).
//
// Model, the discrete form of the paper's eq. (3) at the control period dt:
//   p[k+1] = a p[k] + (1 - a) u[k],   a = exp(-dt / T_p),
// p the measured ZMP, u the ZMP the distribution realised (the control ZMP after the
// support-area clamp). Written as a regression through the command,
//   y[k] = p[k+1] - u[k] = a (p[k] - u[k]) = a phi[k],
// a is one parameter, estimated by recursive least squares with exponential forgetting
// (factor lambda per tick, memory about dt / (1 - lambda)), with an instrumental variable
// (the same regressor on the model's ZMP simulated from the commands) against the bias
// that measurement noise in phi would give. Each update needs the pair to
// be valid (the caller says: both feet's CoP measured, no foot lifting or landing, a
// finite ZMP) and informative: |phi| above `min_excitation_m`, since a ZMP that already
// sits on its command says nothing about the lag. The information is the sum of the used
// phi^2, fading by lambda every tick; below `min_information_m2` the estimate is reported
// (frozen, as no sample moves it) but not `confident`, e.g. after standing still. T_p is bounded to [min_lag_s, max_lag_s].
//
// Real time: configure() validates and may fail; update() and reset() are O(1), allocate
// nothing and never throw.
#pragma once

namespace softwalk {

struct ZmpLagEstimatorConfig {
  double dt_s = 0.005;               ///< control period [s]
  /// lambda in (0, 1]: memory about dt / (1 - lambda), 1 s. 0.995 rather than 0.997 (1.7 s):
  /// the estimate follows a servo drop in a median 2.1 / 2.7 s (x / y, 63 %) instead of
  /// 2.6 / 3.3 s, tracking unchanged on paper_gravel (seeds 8100-8159, docs/identification.md).
  double forgetting = 0.995;
  double initial_lag_s = 0.11;       ///< the estimate before any data [s]
  /// P before any data [1/m^2]: large against 1 / phi^2 (phi ~ 1 cm), so that the first
  /// second of sway, not the initial guess, decides.
  double initial_variance = 1e6;
  double min_excitation_m = 0.002;   ///< |p - u| below this: the sample is skipped [m]
  /// Forgotten sum of phi^2 below this: not confident [m^2]. 2e-4: the paper's walk builds
  /// that much sagittal information in its first step (1e-3 took 7 s, too late for the
  /// adaptation to help; chosen on paper_gravel / brisk_gravel seeds 8100-8109).
  double min_information_m2 = 2e-4;
  double min_lag_s = 0.005;          ///< bounds of the reported T_p [s]
  double max_lag_s = 2.0;
};

/// Why the last sample did or did not move the estimate.
enum class ZmpLagSample : unsigned char {
  Used = 0,
  Invalid,         ///< the caller's validity flag was false, or a value was not finite
  PoorExcitation,  ///< |p - u| below min_excitation_m
  NoPrevious,      ///< first valid sample after a reset or an invalid one: nothing to pair
};
const char* toString(ZmpLagSample sample);

class ZmpLagEstimator {
 public:
  /// False (nothing changed) if a value is out of range or not finite.
  bool configure(const ZmpLagEstimatorConfig& config) noexcept;

  /// Back to the initial estimate, forgetting all data.
  void reset() noexcept;

  /// One control tick: the measured ZMP p[k] and the realised control ZMP u[k] of this
  /// tick, on one axis [m]; `valid` as described above. Pairs p[k] with the previous tick's
  /// (p[k-1], u[k-1]).
  ZmpLagSample update(double measured_zmp_m, double control_zmp_m, bool valid) noexcept;

  /// The estimated lag T_p [s], within [min_lag_s, max_lag_s].
  double lag_s() const noexcept { return lag_s_; }
  /// The estimated pole a = exp(-dt / T_p), and its variance: the RLS P times the
  /// (forgotten) mean squared prediction error.
  double pole() const noexcept { return a_; }
  double variance() const noexcept { return p_ * residual_m2_; }
  /// Forgotten sum of phi^2 [m^2]; confident() is information() >= min_information_m2.
  double information() const noexcept { return information_; }
  bool confident() const noexcept { return information_ >= config_.min_information_m2; }
  /// Standard error of T_p from the variance of a, dT/da = dt / (a ln(a)^2) [s]; only
  /// meaningful once confident().
  double lag_standard_error_s() const noexcept;
  const ZmpLagEstimatorConfig& config() const noexcept { return config_; }

 private:
  void setLagFromPole() noexcept;

  ZmpLagEstimatorConfig config_;
  double a_ = 0.0;
  double p_ = 1.0;
  double information_ = 0.0;
  double residual_m2_ = 0.0;
  double lag_s_ = 0.11;
  double prev_p_ = 0.0;
  double prev_u_ = 0.0;
  double prev_model_ = 0.0;  ///< the model's ZMP from the commands (the instrument)
  bool have_prev_ = false;
};

/// Online T_p of the ZMP-COM gains from the lag estimate (issue 15; docs/identification.md,
/// "Adaptation"). The estimate is the closed loop's first-order lag, a tenth to a twentieth
/// of the T_p that the pole-placement formula of section III-B tracks best with (the
/// zmp_lag_sweep campaign: 0.44 s on the nominal plant, 0.44-0.88 s with servos half as
/// stiff, while the estimate reads 0.02-0.04 s and 0.03-0.08 s). So the design follows
///   T_p* = clamp(design_ratio x estimate, min_lag_s, max_lag_s)   (per axis, 0 = x, 1 = y),
/// moving towards it by at most max_log_rate_per_s in ln T_p per second, and holding while
/// the estimate is not confident (the controller also holds it while not walking). Because
/// the estimate is of the closed loop it grows a little with the design T_p itself; the law
/// settles where both agree, which attracts as long as design_ratio x d(estimate)/d(T_p) < 1
/// (about 0.3 in the sweep).
struct ZmpLagAdaptationConfig {
  bool enabled = false;          ///< false: the gains keep the configured T_p
  /// Design T_p over the estimated lag, per world axis x, y [-] (chosen on seeds 8100-8119
  /// of four walks on gravel: docs/identification.md, "Settings").
  double design_ratio_x = 20.0;
  double design_ratio_y = 15.0;
  double min_lag_s = 0.05;       ///< bounds of the adapted T_p [s]
  double max_lag_s = 1.0;
  double max_log_rate_per_s = 1.0;  ///< |d ln T_p / dt| bound [1/s]: x2.7 in a second at most
  /// False (nothing to do) when a value is out of range or not finite.
  bool valid() const noexcept;
};

/// One tick of the law: the design T_p after `current_s`, given the estimate and its
/// confidence, for a tick of dt_s. O(1), no allocation; returns current_s unchanged when
/// the estimate is not confident or not finite.
double adaptZmpLag(const ZmpLagAdaptationConfig& config, int axis, double current_s, double estimate_s,
                   bool confident, double dt_s) noexcept;

}  // namespace softwalk
