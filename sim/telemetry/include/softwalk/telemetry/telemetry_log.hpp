// The simulator's telemetry log: one LCM event log (lcm::LogFile format, readable by
// lcm-logplayer, lcm-spy and the LCM Python/Java log readers) per run.
//
// Layout of a softwalk log
//   event 0        SOFTWALK_METADATA (log_metadata_t): configuration, joint order, and the
//                  type and fingerprint of every channel.
//   then per tick  one event on each channel below, in this order, all stamped with the
//                  tick's time: SOFTWALK_ROBOT_STATE, SOFTWALK_COMMAND_DESIRED,
//                  SOFTWALK_COMMAND_APPLIED, SOFTWALK_STABILIZER,
//                  SOFTWALK_CONTROLLER_STATUS, SOFTWALK_LOOP_TIMING, SOFTWALK_SIM_TRUTH.
//
// Reproducibility: event timestamps and every utime are the HAL's clock, i.e. SIMULATED
// time in the simulator, never the wall clock. The only wall-clock quantity is the tick
// duration of loop_timing_t, written only when TelemetryLogOptions::record_tick_duration
// is set; without it the same scenario and seed give the same file, byte for byte.
//
// Reading: telemetry_reader.hpp (validated), telemetry_csv.hpp (CSV export).
#pragma once

#include "softwalk/telemetry/telemetry_messages.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lcm {
class LogFile;
struct LogEvent;
}

namespace softwalk::sim {

struct TelemetryLogOptions {
  /// Write the wall-clock duration of each tick into loop_timing_t. Off: the duration
  /// fields are zero and duration_measured is false, so that the log is reproducible.
  bool record_tick_duration = false;
};

/// Writes a softwalk log. open() allocates every message and the encoding buffer; record()
/// then only copies, encodes and writes (stdio buffered), with no allocation.
class TelemetryLog {
 public:
  TelemetryLog();
  ~TelemetryLog();
  TelemetryLog(const TelemetryLog&) = delete;
  TelemetryLog& operator=(const TelemetryLog&) = delete;

  /// Creates (truncates) `path` and writes the metadata event. Throws std::invalid_argument
  /// (no joints, more than kMaxLogJoints, non-positive period) or std::runtime_error (the
  /// file cannot be created or written), each naming the path.
  void open(const std::string& path, const TelemetryLogMetadata& metadata,
            const TelemetryLogOptions& options = {});

  /// One event per channel, all stamped stamp_ns / 1000 [us] (the HAL's clock). The joint
  /// vectors must have the size given at open. `tick_duration_us` is the wall-clock
  /// duration of Controller::update(); it is ignored (written as 0) unless
  /// record_tick_duration was set. Returns false, and latches lastError(), when the log is
  /// not open, a vector has the wrong size or a write failed; it never throws.
  bool record(int64_t tick, int64_t stamp_ns, const hal::RobotState& state,
              const hal::JointCommand& desired, const hal::JointCommand& applied,
              const ControllerTelemetry& telemetry, const EstimatorOutput& estimate,
              const hal::SimGroundTruth& truth, double tick_duration_us);

  /// The optional CAN status event (SOFTWALK_CAN_STATUS), stamped like record()'s. Its
  /// num_joints must be the joint count given at open. Same failure rules as record().
  bool recordCanStatus(int64_t stamp_ns, const softwalk_lcm::can_status_t& status);

  /// Flushes and closes; false if the final flush failed. Safe to call twice.
  bool close();

  bool isOpen() const { return file_ != nullptr; }
  const std::string& lastError() const { return error_; }
  int64_t eventsWritten() const { return events_written_; }
  const std::string& path() const { return path_; }

 private:
  template <class Msg>
  bool write(LogChannel channel, int64_t timestamp_us, const Msg& msg);
  void fail(const char* what);

  std::unique_ptr<lcm::LogFile> file_;
  std::string path_;
  std::string error_;
  TelemetryLogOptions options_;
  int num_joints_ = 0;
  double period_us_ = 0.0;
  int64_t events_written_ = 0;
  int64_t overruns_ = 0;
  double max_tick_duration_us_ = 0.0;
  std::vector<uint8_t> buffer_;
  std::vector<lcm::LogEvent> events_;  ///< one per channel, channel name set at open
  std::unique_ptr<TelemetrySnapshot> snapshot_;  ///< this tick's record, allocated at open
  TelemetryMessages messages_;                   ///< sized at open
};

}  // namespace softwalk::sim
