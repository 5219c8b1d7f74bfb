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
  double forgetting = 0.997;         ///< lambda in (0, 1]: memory about dt / (1 - lambda) (1.7 s)
  double initial_lag_s = 0.11;       ///< the estimate before any data [s]
  /// P before any data [1/m^2]: large against 1 / phi^2 (phi ~ 1 cm), so that the first
  /// second of sway, not the initial guess, decides.
  double initial_variance = 1e6;
  double min_excitation_m = 0.002;   ///< |p - u| below this: the sample is skipped [m]
  double min_information_m2 = 1e-3;  ///< forgotten sum of phi^2 below this: not confident [m^2]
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

}  // namespace softwalk
