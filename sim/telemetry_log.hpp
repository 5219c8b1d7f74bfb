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
// Reading: lcm-gen's C++ decoders trust the array and string lengths in a payload (a
// negative one throws std::length_error, a huge one allocates gigabytes before looking
// at the buffer). readTelemetryLog() therefore checks each event's channel, then the
// payload's fingerprint against the type that channel must carry, then every length
// against the payload size, and only then decodes. Bad events are skipped and counted;
// a file that is not an LCM log, is truncated or has bytes that are no event is reported.
#pragma once

#include "softwalk/controller.hpp"
#include "softwalk/estimator.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/hal/types.hpp"
#include "softwalk/robot_description.hpp"

#include <softwalk_lcm/can_status_t.hpp>
#include <softwalk_lcm/controller_status_t.hpp>
#include <softwalk_lcm/joint_command_t.hpp>
#include <softwalk_lcm/log_metadata_t.hpp>
#include <softwalk_lcm/loop_timing_t.hpp>
#include <softwalk_lcm/robot_state_t.hpp>
#include <softwalk_lcm/sim_truth_t.hpp>
#include <softwalk_lcm/stabilizer_t.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lcm {
class LogFile;
struct LogEvent;
}

namespace softwalk::sim {

struct TelemetrySnapshot;  // telemetry_publisher.hpp

// Channel names. One type per channel (the two command channels share joint_command_t).
inline constexpr const char* SOFTWALK_ROBOT_STATE = "SOFTWALK_ROBOT_STATE";
inline constexpr const char* SOFTWALK_COMMAND_DESIRED = "SOFTWALK_COMMAND_DESIRED";
inline constexpr const char* SOFTWALK_COMMAND_APPLIED = "SOFTWALK_COMMAND_APPLIED";
inline constexpr const char* SOFTWALK_STABILIZER = "SOFTWALK_STABILIZER";
inline constexpr const char* SOFTWALK_CONTROLLER_STATUS = "SOFTWALK_CONTROLLER_STATUS";
inline constexpr const char* SOFTWALK_LOOP_TIMING = "SOFTWALK_LOOP_TIMING";
inline constexpr const char* SOFTWALK_SIM_TRUTH = "SOFTWALK_SIM_TRUTH";
inline constexpr const char* SOFTWALK_METADATA = "SOFTWALK_METADATA";
/// Optional: written only by runs through the CAN HAL, every kCanStatusEveryTicks ticks.
inline constexpr const char* SOFTWALK_CAN_STATUS = "SOFTWALK_CAN_STATUS";
inline constexpr int kCanStatusEveryTicks = 10;

/// The channels of a softwalk log, in the order of a tick's events (metadata last here,
/// although it is the log's first event).
enum class LogChannel : int {
  RobotState = 0,
  CommandDesired,
  CommandApplied,
  Stabilizer,
  ControllerStatus,
  LoopTiming,
  SimTruth,
  Metadata,
  CanStatus,  ///< optional (--hal can), not every tick
};
inline constexpr int kNumLogChannels = 9;

/// Channel name, lcm type name ("softwalk_lcm.stabilizer_t") and fingerprint of a channel.
struct LogChannelInfo {
  LogChannel channel;
  const char* name;
  const char* type_name;
  int64_t type_hash;
};
const std::array<LogChannelInfo, kNumLogChannels>& logChannels();
/// The channel called `name`, or nullptr.
const LogChannelInfo* findLogChannel(const std::string& name);

/// Largest joint count a reader accepts (bounds every joint array before decoding).
inline constexpr int kMaxLogJoints = 1024;

/// What the metadata event says about the run.
struct TelemetryLogMetadata {
  std::string softwalk_version = "unknown";
  std::string git_hash = "unknown";
  std::string scenario_name;
  std::string config_text;  ///< the whole configuration (scenario and robot YAML) as text
  int64_t seed = 0;
  bool simulated = true;
  double control_period_s = 0.005;
  SoleGeometry sole;  ///< for the support area of stabilizer_t
  std::vector<std::string> joint_names;  ///< controller joint order
  int64_t start_stamp_ns = 0;  ///< HAL clock at open (simulated time): the metadata's stamp
};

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
  SoleGeometry sole_;
  int64_t events_written_ = 0;
  int64_t overruns_ = 0;
  double max_tick_duration_us_ = 0.0;
  std::vector<uint8_t> buffer_;
  std::vector<lcm::LogEvent> events_;  ///< one per channel, channel name set at open
  std::unique_ptr<TelemetrySnapshot> snapshot_;  ///< this tick's record, allocated at open

  softwalk_lcm::robot_state_t robot_state_;
  softwalk_lcm::joint_command_t desired_;
  softwalk_lcm::joint_command_t applied_;
  softwalk_lcm::stabilizer_t stabilizer_;
  softwalk_lcm::controller_status_t status_;
  softwalk_lcm::loop_timing_t timing_;
  softwalk_lcm::sim_truth_t truth_;
};

// ---------------------------------------------------------------------------------------
// Reading

/// Why one payload was rejected (PayloadCheck::Ok: it may be decoded).
enum class PayloadCheck {
  Ok = 0,
  TooShort,          ///< shorter than a fingerprint, or than the message's fixed part
  WrongFingerprint,  ///< the first 8 bytes are not the channel's type's fingerprint
  BadLength,         ///< an array or string length is negative or beyond its bound
  SizeMismatch,      ///< the lengths do not add up to the payload size
  DecodeFailed,      ///< the decoder refused it after all the checks
};
const char* toString(PayloadCheck check);

/// Checks that `data` (`size` bytes) is a valid encoding of the type of `channel`: the
/// fingerprint, then every length against its bound and the payload size, without
/// decoding anything. Never allocates more than the payload's size, never throws.
PayloadCheck checkPayload(LogChannel channel, const void* data, int64_t size);

/// The decoded events of a log, in file order. The default handlers ignore the event.
class TelemetryLogVisitor {
 public:
  virtual ~TelemetryLogVisitor() = default;
  virtual void onMetadata(int64_t /*timestamp_us*/, const softwalk_lcm::log_metadata_t&) {}
  virtual void onRobotState(int64_t, const softwalk_lcm::robot_state_t&) {}
  virtual void onCommand(LogChannel /*CommandDesired or CommandApplied*/, int64_t,
                         const softwalk_lcm::joint_command_t&) {}
  virtual void onStabilizer(int64_t, const softwalk_lcm::stabilizer_t&) {}
  virtual void onControllerStatus(int64_t, const softwalk_lcm::controller_status_t&) {}
  virtual void onLoopTiming(int64_t, const softwalk_lcm::loop_timing_t&) {}
  virtual void onSimTruth(int64_t, const softwalk_lcm::sim_truth_t&) {}
  virtual void onCanStatus(int64_t, const softwalk_lcm::can_status_t&) {}
};

enum class LogReadStatus {
  Ok = 0,          ///< every byte of the file was a valid event
  CannotOpen,      ///< missing or unreadable file
  NotAnLcmLog,     ///< empty, or does not start with an LCM event
  NotSoftwalkLog,  ///< an LCM log whose first event is no valid softwalk metadata
  Damaged,         ///< truncated, bytes that are no event, or rejected events (see counts)
};
const char* toString(LogReadStatus status);

struct LogReadResult {
  LogReadStatus status = LogReadStatus::Ok;
  std::string message;  ///< one clear sentence when status != Ok
  int64_t events = 0;   ///< events found in the file
  int64_t decoded = 0;  ///< events handed to the visitor
  int64_t unknown_channel = 0;
  int64_t wrong_fingerprint = 0;
  int64_t bad_payload = 0;  ///< bad lengths, size mismatch, decode refused
  int64_t skipped_bytes = 0;  ///< bytes between events (corruption) and after the last one
  std::array<int64_t, kNumLogChannels> per_channel{};  ///< decoded events by LogChannel

  bool ok() const { return status == LogReadStatus::Ok; }
};

/// Reads `path` with lcm::LogFile, validating every event (checkPayload) before decoding
/// it and handing it to `visitor`. The first event must be valid softwalk metadata whose
/// channel table matches this build's types (a log written with other versions of the
/// types is refused as NotSoftwalkLog, naming the channel). Never throws.
LogReadResult readTelemetryLog(const std::string& path, TelemetryLogVisitor& visitor);

/// Writes one CSV per channel into `dir` (created if missing): robot_state.csv,
/// command_desired.csv, command_applied.csv, stabilizer.csv, controller_status.csv,
/// loop_timing.csv, sim_truth.csv, and metadata.txt. Header row: "field[unit]" names,
/// joint arrays as "position.<joint>[rad]", per-foot arrays as "force_ref_world.left.z[N]".
/// The result is the reading's; a CSV that cannot be written gives CannotOpen.
LogReadResult exportTelemetryCsv(const std::string& log_path, const std::string& dir);

}  // namespace softwalk::sim
