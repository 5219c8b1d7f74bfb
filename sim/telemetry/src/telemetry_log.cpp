#include "softwalk/telemetry/telemetry_log.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace softwalk::sim {

// ---------------------------------------------------------------------------------------
// Writer

TelemetryLog::TelemetryLog() = default;
TelemetryLog::~TelemetryLog() { close(); }

void TelemetryLog::open(const std::string& path, const TelemetryLogMetadata& metadata,
                        const TelemetryLogOptions& options) {
  close();
  const int n = static_cast<int>(metadata.joint_names.size());
  if (n == 0 || n > kMaxSnapshotJoints) {
    throw std::invalid_argument("telemetry log " + path + ": " + std::to_string(n) +
                                " joint names (need 1 to " + std::to_string(kMaxSnapshotJoints) + ")");
  }
  if (!snapshot_) snapshot_ = std::make_unique<TelemetrySnapshot>();
  if (!(metadata.control_period_s > 0.0) || !std::isfinite(metadata.control_period_s)) {
    throw std::invalid_argument("telemetry log " + path + ": control_period_s must be > 0");
  }
  auto file = std::make_unique<lcm::LogFile>(path, "w");
  if (!file->good()) {
    throw std::runtime_error("telemetry log " + path + ": cannot create the file: " +
                             std::strerror(errno));
  }
  path_ = path;
  error_.clear();
  options_ = options;
  num_joints_ = n;
  period_us_ = metadata.control_period_s * 1e6;
  events_written_ = 0;
  overruns_ = 0;
  max_tick_duration_us_ = 0.0;

  messages_.resize(n);
  const softwalk_lcm::log_metadata_t meta = metadataMessage(metadata);

  // One buffer large enough for every per-tick message (and, for the first event, the
  // metadata).
  const int largest = messages_.largestEncodedSize();
  buffer_.assign(static_cast<size_t>(std::max(largest, meta.getEncodedSize())), 0);
  events_.clear();
  for (const LogChannelInfo& c : logChannels()) {
    lcm::LogEvent ev{};
    ev.channel = c.name;
    events_.push_back(ev);
  }
  file_ = std::move(file);
  if (!write(LogChannel::Metadata, meta.utime, meta)) {
    const std::string message = error_;
    close();
    throw std::runtime_error(message);
  }
  buffer_.resize(static_cast<size_t>(largest));
}

void TelemetryLog::fail(const char* what) {
  if (error_.empty()) error_ = "telemetry log " + path_ + ": " + what;
}

template <class Msg>
bool TelemetryLog::write(LogChannel channel, int64_t timestamp_us, const Msg& msg) {
  const int size = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
  if (size < 0) {
    fail("a message did not fit the encoding buffer");
    return false;
  }
  lcm::LogEvent& ev = events_[static_cast<size_t>(channel)];
  ev.eventnum = events_written_;
  ev.timestamp = timestamp_us;
  ev.datalen = size;
  ev.data = buffer_.data();
  if (file_->writeEvent(&ev) != 0) {
    fail("write failed (disk full?)");
    return false;
  }
  ++events_written_;
  return true;
}

bool TelemetryLog::record(int64_t tick, int64_t stamp_ns, const hal::RobotState& state,
                          const hal::JointCommand& desired, const hal::JointCommand& applied,
                          const ControllerTelemetry& tel, const EstimatorOutput& est,
                          const hal::SimGroundTruth& truth, double tick_duration_us) {
  if (!file_) {
    fail("record() on a log that is not open");
    return false;
  }
  const Eigen::Index n = num_joints_;
  if (state.joint_position.size() != n || state.joint_velocity.size() != n ||
      state.joint_torque.size() != n || state.joint_valid.size() != n ||
      desired.position.size() != n || desired.velocity_ff.size() != n ||
      desired.torque_ff.size() != n || applied.position.size() != n ||
      applied.velocity_ff.size() != n || applied.torque_ff.size() != n) {
    fail("record(): a joint vector does not have the size given at open()");
    return false;
  }
  const int64_t utime = stamp_ns / 1000;

  // One conversion for the log and the live publisher (telemetry_messages.hpp).
  using namespace telemetry_detail;
  TelemetrySnapshot& snap = *snapshot_;
  captureSnapshot(snap, num_joints_, tick, stamp_ns, state, desired, applied, tel, est, truth);
  const bool measured = options_.record_tick_duration && std::isfinite(tick_duration_us);
  if (measured) {
    max_tick_duration_us_ = std::max(max_tick_duration_us_, tick_duration_us);
    if (tick_duration_us > period_us_) ++overruns_;
  }
  snap.tick_duration_us = measured ? tick_duration_us : 0.0;
  snap.max_tick_duration_us = max_tick_duration_us_;
  snap.overruns = overruns_;

  TelemetryMessages& m = messages_;
  fillRobotState(m.robot_state, utime, snap);
  fillCommand(m.desired, utime, tick, snap.desired);
  fillCommand(m.applied, utime, tick, snap.applied);
  fillStabilizer(m.stabilizer, utime, snap);
  fillStatus(m.status, utime, snap);
  fillTiming(m.timing, utime, snap, period_us_, options_.record_tick_duration);
  fillTruth(m.truth, snap);

  return write(LogChannel::RobotState, utime, m.robot_state) &&
         write(LogChannel::CommandDesired, utime, m.desired) &&
         write(LogChannel::CommandApplied, utime, m.applied) &&
         write(LogChannel::Stabilizer, utime, m.stabilizer) &&
         write(LogChannel::ControllerStatus, utime, m.status) &&
         write(LogChannel::LoopTiming, utime, m.timing) &&
         write(LogChannel::SimTruth, utime, m.truth);
}

bool TelemetryLog::recordCanStatus(int64_t stamp_ns, const softwalk_lcm::can_status_t& status) {
  if (!file_) {
    fail("recordCanStatus: the log is not open");
    return false;
  }
  if (status.num_joints != num_joints_ || status.num_joints > softwalk_lcm::can_status_t::MAX_JOINTS ||
      status.num_buses < 0 || status.num_buses > softwalk_lcm::can_status_t::MAX_BUSES) {
    fail("recordCanStatus: joint or bus count does not match the log");
    return false;
  }
  return write(LogChannel::CanStatus, stamp_ns / 1000, status);
}

bool TelemetryLog::close() {
  if (!file_) return true;
  const bool flushed = std::fflush(file_->getFilePtr()) == 0;
  if (!flushed) fail("flush failed (disk full?)");
  file_.reset();
  return flushed;
}

}  // namespace softwalk::sim
