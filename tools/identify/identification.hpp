// Offline identification of the ZMP lag T_p (paper eq. 3) and of the sole stiffness
// J(mu0) (paper eq. 14) from logged telemetry. docs/identification.md explains the models,
// the sample selection, the uncertainty and when a value is refused.
//
// Models
//   ZMP lag, per horizontal axis a in {x, y}, output error (the model is simulated from
//   the measured ZMP at the start of each segment, it is not a one-step predictor):
//     T_a zdot_a(t) + z_a(t) = u_a(t - delay) + b_a
//   u the control ZMP, z the measured ZMP, b a constant offset (F/T bias), the pure delay
//   shared by both axes. Discretised exactly for a control held over a tick.
//   Sole, per foot, per row (Kelvin-Voigt, linear about mu0):
//     F_z = F_0 + k_vertical (d_z + tau dd_z/dt)       d_z   the sole's compression [m]
//     M_x = M_0 - k_roll     (t_x + tau dt_x/dt)       t_x   the sole's roll [rad]
//     M_y = M_0 - k_pitch    (t_y + tau dt_y/dt)       t_y   the sole's pitch [rad]
//   with M_x = y_CoP F_z, M_y = -x_CoP F_z the measured moments about the sole origin
//   (sole_admittance.hpp's sign convention), F_0, M_0 offsets and tau a retardation time.
//
// Uncertainty: Gauss-Newton covariance s^2 (J^T J)^-1 at the optimum, inflated by
// (1 + rho) / (1 - rho) for the lag-1 autocorrelation rho of the residuals (the samples
// of a 200 Hz log are far from independent), reported as one standard deviation.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace softwalk::identify {

/// One foot's samples, aligned with the ticks of IdentificationData.
struct FootSeries {
  std::vector<double> force_z_N;      ///< measured vertical force (F/T, sole frame)
  std::vector<double> moment_x_Nm;    ///< y_CoP * F_z about the sole origin
  std::vector<double> moment_y_Nm;    ///< -x_CoP * F_z
  std::vector<double> compression_m;  ///< d_z: sole compression (or -P_z commanded)
  std::vector<double> roll_rad;       ///< t_x: sole roll relative to the ground
  std::vector<double> pitch_rad;      ///< t_y: sole pitch relative to the ground
  std::vector<uint8_t> valid;         ///< 1: in full contact, wrench and displacement valid
};

/// What the log carries, one entry per control tick.
struct IdentificationData {
  double dt_s = 0.005;
  std::vector<double> time_s;
  std::array<std::vector<double>, 2> zmp_control_m;   ///< u, axes x, y (world)
  std::array<std::vector<double>, 2> zmp_measured_m;  ///< z, axes x, y (world)
  std::vector<uint8_t> zmp_valid;  ///< 1: stabilizer active, measured ZMP valid, status OK
  std::array<FootSeries, 2> feet;  ///< index 0 left, 1 right (stabilizer_t SIDE_*)
  std::string displacement_source;  ///< "sim_truth" or "commanded_offsets"
  /// Non-empty: the soles cannot be identified from this log, and why (e.g. uneven ground).
  std::string sole_refusal;
  std::string scenario_name;
  int64_t seed = 0;
  int64_t events = 0;
};

/// A fitted scalar and whether the data determine it.
struct Estimate {
  double value = 0.0;
  double std = 0.0;  ///< one standard deviation (see header)
  bool determined = false;
  std::string reason;  ///< why it is not determined (empty when determined)
};

struct FitOptions {
  double max_relative_std = 0.10;    ///< refuse a value whose std (1 sigma) exceeds this fraction of it
  double min_r2_zmp = 0.5;           ///< refuse the lag of an axis fitted worse than this
  double min_r2_stiffness = 0.9;     ///< refuse a stiffness fitted worse than this
  double min_zmp_excitation_m = 0.003;   ///< std of the control ZMP over the segments
  double min_segment_s = 1.0;        ///< shortest run of valid ZMP samples used
  int min_samples = 200;
  double max_zmp_lag_s = 1.0;
  double max_delay_s = 0.1;
  bool fit_delay = true;             ///< false: delay fixed at 0
  double min_force_z_N = 40.0;       ///< a foot carrying less is not used for stiffness
  double max_cop_fraction = 0.6;     ///< |CoP| beyond this fraction of the half sizes: not used
};

struct ZmpLagFit {
  std::array<Estimate, 2> lag_s;  ///< T_p per axis x, y
  Estimate delay_s;
  std::array<double, 2> offset_m{};  ///< b per axis
  std::array<double, 2> residual_rms_m{};
  std::array<double, 2> r2{};
  std::array<double, 2> excitation_m{};  ///< std of u over the samples used
  int samples = 0;
  int segments = 0;
  int evaluations = 0;
};

/// One row of one sole.
struct StiffnessRowFit {
  Estimate stiffness;      ///< N/m or Nm/rad
  double retardation_s = 0.0;  ///< tau
  double offset = 0.0;     ///< F_0 or M_0
  double residual_rms = 0.0;
  double r2 = 0.0;
  double excitation = 0.0;  ///< std of the displacement over the samples used
  int samples = 0;
};

struct SoleFit {
  StiffnessRowFit vertical, roll, pitch;
};

struct IdentificationResult {
  ZmpLagFit zmp_lag;
  std::array<SoleFit, 2> soles;  ///< left, right
  std::string displacement_source;
  /// True when every value the controller needs (T_p x, y, delay, and vertical, roll,
  /// pitch of both soles) is determined.
  bool complete() const;
};

/// Fits the lag model to the valid runs of at least min_segment_s. Never throws.
ZmpLagFit fitZmpLag(const IdentificationData& data, const FitOptions& options = {});

/// Fits one sole row: force (or moment) against displacement; `sign` is +1 for F_z vs d_z
/// and -1 for the moments (M = M_0 - k t). Samples where `valid` is 0 are skipped.
StiffnessRowFit fitStiffnessRow(const std::vector<double>& displacement,
                                const std::vector<double>& load, const std::vector<uint8_t>& valid,
                                double sign, double dt_s, const FitOptions& options = {});

/// Both soles, three rows each (samples selected by FootSeries::valid and the CoP bound).
std::array<SoleFit, 2> fitSoles(const IdentificationData& data, double sole_half_length_m,
                                double sole_half_width_m, const FitOptions& options = {});

struct LoadOptions {
  /// "auto": sim truth when the log has it, else the commanded offsets. "sim_truth" or
  /// "commanded_offsets" force one.
  std::string displacement = "auto";
};

/// Reads a softwalk log into IdentificationData. Returns false with one clear sentence
/// in `error` for a missing, empty, truncated, corrupt or foreign file and for a log
/// without the needed channels. Never throws.
bool loadIdentificationData(const std::string& log_path, IdentificationData& data,
                            double& sole_half_length_m, double& sole_half_width_m,
                            std::string& error, const LoadOptions& options = {});

/// The whole pipeline on loaded data.
IdentificationResult identify(const IdentificationData& data, double sole_half_length_m,
                              double sole_half_width_m, const FitOptions& options = {});

/// The YAML fragment (docs/identification.md): zmp_lag, sole_stiffness, fit_quality,
/// not_determined. Values that are not determined are left out of zmp_lag and
/// sole_stiffness and listed, with their reason, under not_determined.
std::string toYaml(const IdentificationResult& result, const std::string& log_path,
                   const IdentificationData& data);

/// What the controller takes from that YAML (also accepts the keys inline in a scenario's
/// controller map). Absent values stay empty.
struct IdentifiedParameters {
  std::optional<double> zmp_lag_x_s, zmp_lag_y_s, zmp_delay_s;
  struct Sole {
    std::optional<double> vertical_N_per_m, roll_Nm_per_rad, pitch_Nm_per_rad;
  };
  std::array<Sole, 2> soles;  ///< left, right
};

/// Parses zmp_lag and sole_stiffness of an identification YAML text. Throws
/// std::runtime_error naming the key on a malformed or non-positive value.
IdentifiedParameters parseIdentifiedYaml(const std::string& yaml_text);

}  // namespace softwalk::identify
