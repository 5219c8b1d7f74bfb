// One episode in lockstep: the controller against a backend for a scenario's duration, with
// the ground-truth fall test, the walk's metrics, telemetry and the summary. softwalk-sim
// runs one (or one per CAN fault); a test or a campaign tool calls runEpisode() in-process.
#pragma once

#include "softwalk/run/control_loop.hpp"
#include "softwalk/sim/scenario.hpp"
#include "softwalk/telemetry/telemetry_log.hpp"
#include "softwalk/telemetry/telemetry_publisher.hpp"

#include <csignal>
#include <functional>
#include <string>
#include <vector>

namespace softwalk::run {

/// The harness's fall test on the simulator's truth: the base tilted beyond max_tilt_deg or
/// the COM below min_com_height_m. `tilt_deg` (optional) receives the tilt.
bool fell(const hal::SimGroundTruth& truth, const sim::FallDetectionConfig& fall, double* tilt_deg = nullptr);

/// Running statistics of a walk for the summary, against the WPG's reference while the
/// controller walks: the simulator's true COM (what the robot did, not what the estimator
/// thinks it did), the ZMP measured by the F/T sensors, and the ticks the measured ZMP spent
/// outside the support area of the feet the reference has on the ground.
struct WalkMetrics {
  double com_error_sq_sum = 0.0;
  double zmp_error_sq_sum = 0.0;
  long long samples = 0;
  long long zmp_outside_ticks = 0;
  long long ik_ticks = 0;              ///< ticks the whole-body kinematics ran (any state)
  long long ik_closed_form_ticks = 0;  ///< of which solved by the closed-form legs
  /// The estimator against the truth while walking: its horizontal COM, and the base
  /// heading (odometry: anchors, gyro).
  double com_estimate_sq_sum = 0.0;
  double max_heading_error_rad = 0.0;

  void observe(const ControllerTelemetry& tel, const EstimatorOutput& est, const hal::SimGroundTruth& truth);
  double comRms() const;
  double zmpRms() const;
  double comEstimateRms() const;
};

struct EpisodeOptions {
  double run_s = 0.0;          ///< simulated duration [s]
  bool stop_on_fall = true;    ///< false: a fault episode goes on (the safe state matters)
  sim::FallDetectionConfig fall;
  sim::TelemetryLog* log = nullptr;           ///< every tick, when open
  sim::TelemetryPublisher* live = nullptr;    ///< every tick, when running
  /// Before each tick (the simulator's disturbances: PushSchedule).
  std::function<void()> before_tick;
  /// After each tick's bookkeeping, before the truth is logged (a renderer's frame). False
  /// ends the episode with `error`.
  std::function<bool(RunError& error)> after_tick;
  /// Progress: called every tenth of the episode with the ticks done.
  std::function<void(long long ticks_done, long long num_ticks)> progress;
  /// Polled before every tick; a non-zero signal number ends the episode there
  /// (EpisodeResult::interrupted_by). Null: never.
  const volatile std::sig_atomic_t* stop_signal = nullptr;
};

struct EpisodeResult {
  long long num_ticks = 0;
  long long ticks_done = 0;
  bool fell = false;
  double fell_at_s = -1.0;
  bool hal_failed = false;
  bool non_finite = false;   ///< a non-finite joint reading or applied command
  bool completed = false;    ///< ran its duration, walk finished, no fall, failsafe or HAL failure
  int interrupted_by = 0;    ///< the signal that ended the episode early (SIGINT, SIGTERM), or 0
  std::string failure;       ///< the first reason it did not complete; empty if it did
  double max_tilt_deg = 0.0;
  double wall_s = 0.0;
  double sim_s = 0.0;
  std::vector<double> tick_us;  ///< Controller::update() per tick, wall clock
  WalkMetrics metrics;
  Eigen::Vector3d com_start = Eigen::Vector3d::Zero();
  hal::SimGroundTruth truth;  ///< at the end
};

/// "SIGINT", "SIGTERM", "SIGHUP", else "a signal".
const char* signalName(int signal_number);

/// The whole text of a file ("" if it cannot be read): the configuration a log records.
std::string readTextFile(const std::string& path);

/// The metadata of a run's log and live stream: this build's version and commit, the
/// scenario's name, `config_text` (the files it was configured with), the seed, whether the
/// robot is simulated, the control period, the sole and the controller's joint order.
/// Stamped `start_stamp_ns` (the HAL clock when telemetry starts).
sim::TelemetryLogMetadata runMetadata(const ControlLoop& loop, const Scenario& scenario, const std::string& config_text,
                                      int64_t seed, bool simulated, int64_t start_stamp_ns);

/// Runs the activated loop for options.run_s in lockstep, then deactivates. False when the
/// episode was aborted (a log write, options.after_tick): `error` says why; a fall, a
/// failsafe or a HAL failure is a result, not an abort.
bool runEpisode(ControlLoop& loop, const sim::SimScenario& scenario, const EpisodeOptions& options,
                EpisodeResult& result, RunError& error);

/// The episode's summary: scenario, seed, hal, the outcome, the metrics, the safety filter's
/// events, the world (Backend::summarizeWorld-like fields from `backend`), tick timing, the
/// controller's final state and the backend's counters. Keys are added, never renamed.
void summarizeEpisode(const ControlLoop& loop, const sim::SimScenario& scenario, uint64_t seed,
                      const EpisodeResult& result, JsonSummary& summary);

}  // namespace softwalk::run
