// Reading a softwalk log. lcm-gen's C++ decoders trust the array and string lengths in a
// payload (a negative one throws std::length_error, a huge one allocates gigabytes before
// looking at the buffer). readTelemetryLog() therefore checks each event's channel, then
// the payload's fingerprint against the type that channel must carry, then every length
// against the payload size, and only then decodes. Bad events are skipped and counted; a
// file that is not an LCM log, is truncated or has bytes that are no event is reported.
#pragma once

#include "softwalk/telemetry/telemetry_messages.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace softwalk::sim {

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

}  // namespace softwalk::sim
