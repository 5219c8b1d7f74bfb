#include "telemetry_log.hpp"
#include "telemetry_publisher.hpp"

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

namespace {

constexpr int kLeft = 0;
constexpr int kRight = 1;

// An LCM log event on disk: marker, event number, timestamp, channel length, data length,
// channel, data (lcm eventlog format, big-endian).
constexpr uint8_t kLcmEventMarker[4] = {0xED, 0xA1, 0xDA, 0x01};
constexpr int64_t kEventHeaderBytes = 4 + 8 + 8 + 4 + 4;

// Bounds of the metadata's arrays and strings (a reader refuses more before decoding).
constexpr int32_t kMaxLogChannels = 256;
constexpr int64_t kMaxNameBytes = 4096;            ///< joint, channel, type names, version
constexpr int64_t kMaxConfigTextBytes = 16 << 20;  ///< the configuration text

template <class Msg>
std::string typeName() {
  return std::string("softwalk_lcm.") + Msg::getTypeName();
}

const std::array<LogChannelInfo, kNumLogChannels>& channelTable() {
  static const std::array<LogChannelInfo, kNumLogChannels> table = [] {
    using namespace softwalk_lcm;
    static const std::string names[] = {typeName<robot_state_t>(),    typeName<joint_command_t>(),
                                        typeName<stabilizer_t>(),     typeName<controller_status_t>(),
                                        typeName<loop_timing_t>(),    typeName<sim_truth_t>(),
                                        typeName<log_metadata_t>(),   typeName<can_status_t>()};
    return std::array<LogChannelInfo, kNumLogChannels>{{
        {LogChannel::RobotState, SOFTWALK_ROBOT_STATE, names[0].c_str(), robot_state_t::getHash()},
        {LogChannel::CommandDesired, SOFTWALK_COMMAND_DESIRED, names[1].c_str(), joint_command_t::getHash()},
        {LogChannel::CommandApplied, SOFTWALK_COMMAND_APPLIED, names[1].c_str(), joint_command_t::getHash()},
        {LogChannel::Stabilizer, SOFTWALK_STABILIZER, names[2].c_str(), stabilizer_t::getHash()},
        {LogChannel::ControllerStatus, SOFTWALK_CONTROLLER_STATUS, names[3].c_str(),
         controller_status_t::getHash()},
        {LogChannel::LoopTiming, SOFTWALK_LOOP_TIMING, names[4].c_str(), loop_timing_t::getHash()},
        {LogChannel::SimTruth, SOFTWALK_SIM_TRUTH, names[5].c_str(), sim_truth_t::getHash()},
        {LogChannel::Metadata, SOFTWALK_METADATA, names[6].c_str(), log_metadata_t::getHash()},
        {LogChannel::CanStatus, SOFTWALK_CAN_STATUS, names[7].c_str(), can_status_t::getHash()},
    }};
  }();
  return table;
}

int channelIndex(LogChannel c) { return static_cast<int>(c); }

// The messages are filled by telemetry_detail (telemetry_publisher.hpp), shared with the
// live publisher; here they are only sized.

void resizeJoints(softwalk_lcm::robot_state_t& m, int n) {
  m.num_joints = n;
  m.joint_position.assign(static_cast<size_t>(n), 0.0);
  m.joint_velocity.assign(static_cast<size_t>(n), 0.0);
  m.joint_torque.assign(static_cast<size_t>(n), 0.0);
  m.joint_valid.assign(static_cast<size_t>(n), 0);
}
void resizeJoints(softwalk_lcm::joint_command_t& m, int n) {
  m.num_joints = n;
  m.position.assign(static_cast<size_t>(n), 0.0);
  m.velocity_ff.assign(static_cast<size_t>(n), 0.0);
  m.torque_ff.assign(static_cast<size_t>(n), 0.0);
}

// ---- wire-level checks ----

int64_t readBigEndian(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  if (bytes == 4) return static_cast<int32_t>(static_cast<uint32_t>(v));
  return static_cast<int64_t>(v);
}

/// Walks an encoded message field by field, checking each length before it is used.
class WireCursor {
 public:
  WireCursor(const uint8_t* data, int64_t size) : data_(data), size_(size) {}

  bool skip(int64_t bytes) {
    if (!ok()) return false;
    if (bytes < 0 || size_ - pos_ < bytes) return fail(PayloadCheck::TooShort);
    pos_ += bytes;
    return true;
  }
  bool int32(int32_t& v) {
    if (!skip(4)) return false;
    v = static_cast<int32_t>(readBigEndian(data_ + pos_ - 4, 4));
    return true;
  }
  /// An array length in [0, max].
  bool length(int32_t max, int32_t& n) {
    if (!int32(n)) return false;
    if (n < 0 || n > max) return fail(PayloadCheck::BadLength);
    return true;
  }
  /// An LCM string: int32 length including the terminating NUL, the bytes, the NUL.
  bool string(int64_t max_bytes) {
    int32_t len = 0;
    if (!int32(len)) return false;
    if (len < 1 || len > max_bytes + 1) return fail(PayloadCheck::BadLength);
    if (size_ - pos_ < len) return fail(PayloadCheck::TooShort);
    if (data_[pos_ + len - 1] != 0) return fail(PayloadCheck::BadLength);
    pos_ += len;
    return true;
  }
  bool ok() const { return error_ == PayloadCheck::Ok; }
  PayloadCheck error() const { return error_; }
  int64_t remaining() const { return size_ - pos_; }

 private:
  bool fail(PayloadCheck e) {
    if (error_ == PayloadCheck::Ok) error_ = e;
    return false;
  }
  const uint8_t* data_;
  int64_t size_;
  int64_t pos_ = 0;
  PayloadCheck error_ = PayloadCheck::Ok;
};

bool fingerprintIs(const uint8_t* data, int64_t size, int64_t hash) {
  return size >= 8 && readBigEndian(data, 8) == hash;
}

/// Types whose only dimension is num_joints, right after the fingerprint, utime and tick
/// (lcmtypes/README.md: dimension fields come first): the encoded size is fixed + n * per.
template <class Msg>
PayloadCheck checkJointMessage(const uint8_t* data, int64_t size) {
  struct Layout {
    int64_t fixed;
    int64_t per_joint;
  };
  static const Layout layout = [] {
    Msg m;
    resizeJoints(m, 0);
    const int64_t fixed = m.getEncodedSize();
    resizeJoints(m, 1);
    return Layout{fixed, m.getEncodedSize() - fixed};
  }();
  constexpr int64_t kDimOffset = 8 + 8 + 8;  // fingerprint, utime, tick
  if (size < layout.fixed) return PayloadCheck::TooShort;
  const int64_t n = readBigEndian(data + kDimOffset, 4);
  if (n < 0 || n > kMaxLogJoints) return PayloadCheck::BadLength;
  if (size != layout.fixed + n * layout.per_joint) return PayloadCheck::SizeMismatch;
  return PayloadCheck::Ok;
}

template <class Msg>
PayloadCheck checkFixedMessage(int64_t size) {
  static const int64_t expected = Msg().getEncodedSize();
  if (size < expected) return PayloadCheck::TooShort;
  return size == expected ? PayloadCheck::Ok : PayloadCheck::SizeMismatch;
}

/// log_metadata_t field by field, in the order of lcmtypes/log_metadata_t.lcm.
PayloadCheck checkMetadata(const uint8_t* data, int64_t size) {
  WireCursor c(data, size);
  int32_t num_joints = 0, num_channels = 0, version = 0;
  c.skip(8 + 8 + 8);  // fingerprint, utime, tick
  c.length(kMaxLogJoints, num_joints);
  c.length(kMaxLogChannels, num_channels);
  c.int32(version);
  c.string(kMaxNameBytes);  // softwalk_version
  c.string(kMaxNameBytes);  // git_hash
  c.string(kMaxNameBytes);  // scenario_name
  c.skip(8 + 1 + 3 * 8);    // seed, simulated, control period, sole half-length, half-width
  c.string(kMaxConfigTextBytes);
  for (int32_t i = 0; i < num_joints && c.ok(); ++i) c.string(kMaxNameBytes);
  for (int32_t i = 0; i < num_channels && c.ok(); ++i) c.string(kMaxNameBytes);
  for (int32_t i = 0; i < num_channels && c.ok(); ++i) c.string(kMaxNameBytes);
  c.skip(8 * static_cast<int64_t>(num_channels));
  if (!c.ok()) return c.error();
  return c.remaining() == 0 ? PayloadCheck::Ok : PayloadCheck::SizeMismatch;
}

std::string hex(int64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%016llx",
                static_cast<unsigned long long>(static_cast<uint64_t>(v)));
  return buf;
}

}  // namespace

const std::array<LogChannelInfo, kNumLogChannels>& logChannels() { return channelTable(); }

const LogChannelInfo* findLogChannel(const std::string& name) {
  for (const LogChannelInfo& c : channelTable()) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

const char* toString(PayloadCheck check) {
  switch (check) {
    case PayloadCheck::Ok: return "ok";
    case PayloadCheck::TooShort: return "payload too short";
    case PayloadCheck::WrongFingerprint: return "wrong type fingerprint";
    case PayloadCheck::BadLength: return "array or string length out of bounds";
    case PayloadCheck::SizeMismatch: return "lengths do not match the payload size";
    case PayloadCheck::DecodeFailed: return "decoder refused the payload";
  }
  return "unknown";
}

const char* toString(LogReadStatus status) {
  switch (status) {
    case LogReadStatus::Ok: return "ok";
    case LogReadStatus::CannotOpen: return "cannot open";
    case LogReadStatus::NotAnLcmLog: return "not an LCM log";
    case LogReadStatus::NotSoftwalkLog: return "not a softwalk log";
    case LogReadStatus::Damaged: return "damaged";
  }
  return "unknown";
}

PayloadCheck checkPayload(LogChannel channel, const void* data, int64_t size) {
  using namespace softwalk_lcm;
  const auto* bytes = static_cast<const uint8_t*>(data);
  if (bytes == nullptr || size < 8) return PayloadCheck::TooShort;
  const LogChannelInfo& info = channelTable()[static_cast<size_t>(channelIndex(channel))];
  if (!fingerprintIs(bytes, size, info.type_hash)) return PayloadCheck::WrongFingerprint;
  switch (channel) {
    case LogChannel::RobotState: return checkJointMessage<robot_state_t>(bytes, size);
    case LogChannel::CommandDesired:
    case LogChannel::CommandApplied: return checkJointMessage<joint_command_t>(bytes, size);
    case LogChannel::Stabilizer: return checkFixedMessage<stabilizer_t>(size);
    case LogChannel::ControllerStatus: return checkFixedMessage<controller_status_t>(size);
    case LogChannel::LoopTiming: return checkFixedMessage<loop_timing_t>(size);
    case LogChannel::SimTruth: return checkFixedMessage<sim_truth_t>(size);
    case LogChannel::Metadata: return checkMetadata(bytes, size);
    case LogChannel::CanStatus: return checkFixedMessage<can_status_t>(size);
  }
  return PayloadCheck::WrongFingerprint;
}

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
  sole_ = metadata.sole;
  events_written_ = 0;
  overruns_ = 0;
  max_tick_duration_us_ = 0.0;

  robot_state_ = {};
  desired_ = {};
  applied_ = {};
  stabilizer_ = {};
  status_ = {};
  timing_ = {};
  truth_ = {};
  resizeJoints(robot_state_, n);
  resizeJoints(desired_, n);
  resizeJoints(applied_, n);

  softwalk_lcm::log_metadata_t meta{};
  meta.utime = metadata.start_stamp_ns / 1000;
  meta.tick = 0;
  meta.format_version = softwalk_lcm::log_metadata_t::LOG_FORMAT_VERSION;
  meta.softwalk_version = metadata.softwalk_version;
  meta.git_hash = metadata.git_hash;
  meta.scenario_name = metadata.scenario_name;
  meta.seed = metadata.seed;
  meta.simulated = metadata.simulated;
  meta.control_period_s = metadata.control_period_s;
  meta.sole_half_length_m = metadata.sole.half_length_m;
  meta.sole_half_width_m = metadata.sole.half_width_m;
  meta.config_text = metadata.config_text;
  meta.num_joints = n;
  meta.joint_names = metadata.joint_names;
  for (const LogChannelInfo& c : channelTable()) {
    meta.channels.push_back(c.name);
    meta.type_names.push_back(c.type_name);
    meta.type_hashes.push_back(c.type_hash);
  }
  meta.num_channels = static_cast<int32_t>(meta.channels.size());

  // One buffer large enough for every per-tick message.
  const int largest = std::max({robot_state_.getEncodedSize(), desired_.getEncodedSize(),
                                stabilizer_.getEncodedSize(), status_.getEncodedSize(),
                                timing_.getEncodedSize(), truth_.getEncodedSize(),
                                softwalk_lcm::can_status_t().getEncodedSize()});
  buffer_.assign(static_cast<size_t>(std::max(largest, meta.getEncodedSize())), 0);
  events_.clear();
  for (const LogChannelInfo& c : channelTable()) {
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
  lcm::LogEvent& ev = events_[static_cast<size_t>(channelIndex(channel))];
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

  // One conversion for the log and the live publisher (telemetry_publisher.hpp).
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

  fillRobotState(robot_state_, utime, snap);
  fillCommand(desired_, utime, tick, snap.desired);
  fillCommand(applied_, utime, tick, snap.applied);
  fillStabilizer(stabilizer_, utime, snap, sole_);
  fillStatus(status_, utime, snap);
  fillTiming(timing_, utime, snap, period_us_, options_.record_tick_duration);
  fillTruth(truth_, snap);

  return write(LogChannel::RobotState, utime, robot_state_) &&
         write(LogChannel::CommandDesired, utime, desired_) &&
         write(LogChannel::CommandApplied, utime, applied_) &&
         write(LogChannel::Stabilizer, utime, stabilizer_) &&
         write(LogChannel::ControllerStatus, utime, status_) &&
         write(LogChannel::LoopTiming, utime, timing_) &&
         write(LogChannel::SimTruth, utime, truth_);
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

// ---------------------------------------------------------------------------------------
// Reader

namespace {

template <class Msg>
bool decodeChecked(const lcm::LogEvent& ev, Msg& msg) {
  msg = Msg{};  // lcm 1.3.1 leaves old contents in zero-length arrays
  try {
    return msg.decode(ev.data, 0, ev.datalen) == ev.datalen;
  } catch (const std::exception&) {  // cannot happen after checkPayload; never let it out
    return false;
  }
}

/// Checks the metadata's channel table against this build's types. Empty: consistent.
std::string checkChannelTable(const softwalk_lcm::log_metadata_t& meta) {
  if (meta.format_version != softwalk_lcm::log_metadata_t::LOG_FORMAT_VERSION) {
    return "log format version " + std::to_string(meta.format_version) + ", this reader reads " +
           std::to_string(softwalk_lcm::log_metadata_t::LOG_FORMAT_VERSION);
  }
  for (int32_t i = 0; i < meta.num_channels; ++i) {
    const auto si = static_cast<size_t>(i);
    const LogChannelInfo* info = findLogChannel(meta.channels[si]);
    if (info == nullptr) continue;  // a channel this build does not know: its events are skipped
    if (meta.type_hashes[si] != info->type_hash || meta.type_names[si] != info->type_name) {
      return "channel " + meta.channels[si] + " carries " + meta.type_names[si] + " (fingerprint " +
             hex(meta.type_hashes[si]) + "); this build reads " + info->type_name + " (fingerprint " +
             hex(info->type_hash) + "): a different version of the type, see lcmtypes/README.md";
    }
  }
  return {};
}

}  // namespace

/// The LCM reader allocates whatever length the next event header claims before it checks
/// the file (a 60-byte file can ask for 2 GiB). Find the header it will read next (at the
/// next event marker from the current position: normally right there) and check its
/// lengths against the bytes left. The file position is restored. Returns false with `why`
/// set for a header that claims more than the file holds.
static bool nextEventFits(std::FILE* f, int64_t file_size, std::string& why) {
  const long pos = std::ftell(f);
  if (pos < 0) return true;
  int64_t marker_at = -1;
  uint8_t h[kEventHeaderBytes];
  if (std::fread(h, 1, 4, f) == 4 && std::equal(h, h + 4, kLcmEventMarker)) {
    marker_at = pos;
  } else {  // garbage before the next event: scan for its marker as LCM will
    std::vector<uint8_t> buf(65536);
    for (int64_t base = pos; marker_at < 0 && base + 4 <= file_size;) {
      std::fseek(f, static_cast<long>(base), SEEK_SET);
      const size_t n = std::fread(buf.data(), 1, buf.size(), f);
      if (n < 4) break;
      for (size_t i = 0; i + 4 <= n && marker_at < 0; ++i) {
        if (std::equal(kLcmEventMarker, kLcmEventMarker + 4, buf.begin() + static_cast<long>(i))) {
          marker_at = base + static_cast<int64_t>(i);
        }
      }
      base += static_cast<int64_t>(n) - 3;
    }
  }
  bool ok = true;
  if (marker_at >= 0 && marker_at + kEventHeaderBytes <= file_size) {
    std::fseek(f, static_cast<long>(marker_at), SEEK_SET);
    if (std::fread(h, 1, sizeof(h), f) == sizeof(h)) {
      auto be32 = [&](int at) {
        return (uint32_t{h[at]} << 24) | (uint32_t{h[at + 1]} << 16) | (uint32_t{h[at + 2]} << 8) |
               uint32_t{h[at + 3]};
      };
      const int64_t channel_len = be32(20), data_len = be32(24);
      const int64_t left = file_size - (marker_at + kEventHeaderBytes);
      if (channel_len > 1024 || channel_len + data_len > left) {
        why = "the event at offset " + std::to_string(marker_at) + " claims " +
              std::to_string(channel_len + data_len) + " bytes but only " + std::to_string(left) +
              " are left (truncated or corrupt)";
        ok = false;
      }
    }
  }
  std::fseek(f, pos, SEEK_SET);
  return ok;
}

LogReadResult readTelemetryLog(const std::string& path, TelemetryLogVisitor& visitor) {
  LogReadResult r;
  auto finish = [&](LogReadStatus status, const std::string& message) {
    r.status = status;
    r.message = path + ": " + message;
    return r;
  };

  // The LCM reader silently skips anything until the next event marker; check the start
  // and the size ourselves so that a foreign file is named as such.
  int64_t file_size = 0;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) return finish(LogReadStatus::CannotOpen, std::string("cannot open: ") + std::strerror(errno));
    in.seekg(0, std::ios::end);
    file_size = static_cast<int64_t>(in.tellg());
    if (file_size <= 0) return finish(LogReadStatus::NotAnLcmLog, "empty file, not an LCM log");
    in.seekg(0);
    uint8_t head[4] = {0, 0, 0, 0};
    in.read(reinterpret_cast<char*>(head), 4);
    if (in.gcount() != 4 || !std::equal(head, head + 4, kLcmEventMarker)) {
      return finish(LogReadStatus::NotAnLcmLog,
                    "not an LCM log (it does not start with the LCM event marker 0xEDA1DA01)");
    }
  }
  lcm::LogFile file(path, "r");
  if (!file.good()) return finish(LogReadStatus::CannotOpen, std::string("cannot open: ") + std::strerror(errno));

  std::string first_problem;
  auto problem = [&](const std::string& what) {
    if (first_problem.empty()) first_problem = what;
  };
  int64_t prev_end = 0;
  int32_t num_joints = -1;  // from the metadata
  std::string lie;
  while (true) {
    if (!nextEventFits(file.getFilePtr(), file_size, lie)) {
      problem(lie);
      break;
    }
    const lcm::LogEvent* ev = file.readNextEvent();
    if (!ev) break;
    const int64_t end = static_cast<int64_t>(std::ftell(file.getFilePtr()));
    const int64_t start = end - kEventHeaderBytes - static_cast<int64_t>(ev->channel.size()) - ev->datalen;
    if (start > prev_end) {
      r.skipped_bytes += start - prev_end;
      problem(std::to_string(start - prev_end) + " bytes at offset " + std::to_string(prev_end) +
              " are not an LCM event");
    }
    prev_end = end;
    const int64_t event_index = r.events++;
    const std::string where = "event " + std::to_string(event_index) + " on channel '" + ev->channel + "'";

    if (event_index == 0) {
      if (ev->channel != SOFTWALK_METADATA) {
        return finish(LogReadStatus::NotSoftwalkLog, "the first event is on channel '" + ev->channel +
                                                         "', not " + SOFTWALK_METADATA + ": not a softwalk log");
      }
      const PayloadCheck check = checkPayload(LogChannel::Metadata, ev->data, ev->datalen);
      softwalk_lcm::log_metadata_t meta;
      if (check != PayloadCheck::Ok || !decodeChecked(*ev, meta)) {
        return finish(LogReadStatus::NotSoftwalkLog,
                      std::string("the metadata event is invalid (") +
                          toString(check == PayloadCheck::Ok ? PayloadCheck::DecodeFailed : check) + ")");
      }
      const std::string table = checkChannelTable(meta);
      if (!table.empty()) return finish(LogReadStatus::NotSoftwalkLog, table);
      num_joints = meta.num_joints;
      ++r.decoded;
      ++r.per_channel[static_cast<size_t>(channelIndex(LogChannel::Metadata))];
      visitor.onMetadata(ev->timestamp, meta);
      continue;
    }

    const LogChannelInfo* info = findLogChannel(ev->channel);
    if (info == nullptr) {
      ++r.unknown_channel;
      continue;
    }
    if (info->channel == LogChannel::Metadata) {
      ++r.bad_payload;
      problem(where + ": a second metadata event");
      continue;
    }
    PayloadCheck check = checkPayload(info->channel, ev->data, ev->datalen);
    if (check == PayloadCheck::WrongFingerprint) {
      ++r.wrong_fingerprint;
      problem(where + ": " + toString(check) + " (expected " + info->type_name + ")");
      continue;
    }
    if (check != PayloadCheck::Ok) {
      ++r.bad_payload;
      problem(where + ": " + toString(check));
      continue;
    }
    bool ok = false;
    auto jointsMatch = [&](int32_t n) {
      if (n == num_joints) return true;
      check = PayloadCheck::SizeMismatch;
      return false;
    };
    switch (info->channel) {
      case LogChannel::RobotState: {
        softwalk_lcm::robot_state_t m;
        ok = decodeChecked(*ev, m) && jointsMatch(m.num_joints);
        if (ok) visitor.onRobotState(ev->timestamp, m);
        break;
      }
      case LogChannel::CommandDesired:
      case LogChannel::CommandApplied: {
        softwalk_lcm::joint_command_t m;
        ok = decodeChecked(*ev, m) && jointsMatch(m.num_joints);
        if (ok) visitor.onCommand(info->channel, ev->timestamp, m);
        break;
      }
      case LogChannel::Stabilizer: {
        softwalk_lcm::stabilizer_t m;
        ok = decodeChecked(*ev, m);
        if (ok) visitor.onStabilizer(ev->timestamp, m);
        break;
      }
      case LogChannel::ControllerStatus: {
        softwalk_lcm::controller_status_t m;
        ok = decodeChecked(*ev, m);
        if (ok) visitor.onControllerStatus(ev->timestamp, m);
        break;
      }
      case LogChannel::LoopTiming: {
        softwalk_lcm::loop_timing_t m;
        ok = decodeChecked(*ev, m);
        if (ok) visitor.onLoopTiming(ev->timestamp, m);
        break;
      }
      case LogChannel::SimTruth: {
        softwalk_lcm::sim_truth_t m;
        ok = decodeChecked(*ev, m);
        if (ok) visitor.onSimTruth(ev->timestamp, m);
        break;
      }
      case LogChannel::CanStatus: {
        softwalk_lcm::can_status_t m;
        ok = decodeChecked(*ev, m) && m.num_buses >= 0 && m.num_buses <= softwalk_lcm::can_status_t::MAX_BUSES &&
             jointsMatch(m.num_joints);
        if (ok) visitor.onCanStatus(ev->timestamp, m);
        break;
      }
      case LogChannel::Metadata: break;
    }
    if (!ok) {
      ++r.bad_payload;
      problem(where + ": " +
              (check == PayloadCheck::SizeMismatch ? std::string("joint count differs from the metadata's")
                                                   : std::string(toString(PayloadCheck::DecodeFailed))));
      continue;
    }
    ++r.decoded;
    ++r.per_channel[static_cast<size_t>(channelIndex(info->channel))];
  }

  if (r.events == 0) return finish(LogReadStatus::NotAnLcmLog, "no complete LCM event in the file");
  if (prev_end < file_size) {
    r.skipped_bytes += file_size - prev_end;
    problem("the file ends inside an event at byte " + std::to_string(prev_end) + " of " +
            std::to_string(file_size) + " (truncated)");
  }
  const int64_t rejected = r.wrong_fingerprint + r.bad_payload;
  if (rejected > 0 || r.skipped_bytes > 0) {
    std::ostringstream msg;
    msg << "damaged log: " << rejected << " of " << r.events << " events rejected ("
        << r.wrong_fingerprint << " wrong fingerprint, " << r.bad_payload << " bad payload), "
        << r.skipped_bytes << " bytes not in any event; first problem: " << first_problem;
    return finish(LogReadStatus::Damaged, msg.str());
  }
  if (r.unknown_channel > 0) {
    r.message = path + ": ignored " + std::to_string(r.unknown_channel) +
                " events on channels softwalk does not write";
  }
  return r;
}

// ---------------------------------------------------------------------------------------
// CSV export

namespace {

const char* const kSideNames[2] = {"left", "right"};
const char* const kAxes[3] = {"x", "y", "z"};
const char* const kQuat[4] = {"w", "x", "y", "z"};
const char* const kWrenchNames[6] = {"fx", "fy", "fz", "cop_x", "cop_y", "tz"};
const char* const kWrenchUnits[6] = {"N", "N", "N", "m", "m", "Nm"};
const char* const kOffsetNames[6] = {"px", "py", "pz", "rx", "ry", "rz"};
const char* const kOffsetUnits[6] = {"m", "m", "m", "rad", "rad", "rad"};
const char* const kRateUnits[6] = {"m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"};

/// Builds one CSV row; on the first row also the header.
class Row {
 public:
  explicit Row(bool with_header) : with_header_(with_header) {}

  void num(const std::string& name, const char* unit, double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    cell(name, unit, buf);
  }
  void integer(const std::string& name, const char* unit, int64_t v) {
    cell(name, unit, std::to_string(v));
  }
  template <size_t N>
  void vec(const std::string& name, const char* unit, const double (&v)[N],
           const char* const* labels = kAxes) {
    for (size_t i = 0; i < N; ++i) num(name + "." + labels[i], unit, v[i]);
  }
  void quat(const std::string& name, const double (&v)[4]) {
    for (size_t i = 0; i < 4; ++i) num(name + "." + kQuat[i], "-", v[i]);
  }
  template <size_t N>
  void perSide(const std::string& name, const char* unit, const double (&v)[2][N],
               const char* const* labels = kAxes) {
    for (int s = 0; s < 2; ++s) {
      for (size_t i = 0; i < N; ++i) num(name + "." + kSideNames[s] + "." + labels[i], unit, v[s][i]);
    }
  }
  template <size_t N>
  void perSide6(const std::string& name, const double (&v)[2][N], const char* const* labels,
                const char* const* units) {
    for (int s = 0; s < 2; ++s) {
      for (size_t i = 0; i < N; ++i) num(name + "." + kSideNames[s] + "." + labels[i], units[i], v[s][i]);
    }
  }
  template <class T>
  void sides(const std::string& name, const char* unit, const T (&v)[2]) {
    for (int s = 0; s < 2; ++s) {
      if constexpr (std::is_floating_point_v<T>) {
        num(name + "." + kSideNames[s], unit, v[s]);
      } else {
        integer(name + "." + kSideNames[s], unit, static_cast<int64_t>(v[s]));
      }
    }
  }

  const std::string& header() const { return header_; }
  const std::string& values() const { return values_; }

 private:
  void cell(const std::string& name, const char* unit, const std::string& value) {
    if (!values_.empty()) values_ += ',';
    values_ += value;
    if (with_header_) {
      if (!header_.empty()) header_ += ',';
      header_ += name + "[" + unit + "]";
    }
  }
  bool with_header_;
  std::string header_;
  std::string values_;
};

void columns(Row& r, int64_t ts, const softwalk_lcm::robot_state_t& m, const std::vector<std::string>& joints) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  for (int i = 0; i < m.num_joints; ++i) r.num("position." + joints[static_cast<size_t>(i)], "rad", m.joint_position[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("velocity." + joints[static_cast<size_t>(i)], "rad/s", m.joint_velocity[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("torque." + joints[static_cast<size_t>(i)], "Nm", m.joint_torque[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.integer("valid." + joints[static_cast<size_t>(i)], "-", m.joint_valid[static_cast<size_t>(i)]);
  r.vec("ft_left_force", "N", m.ft_left_force);
  r.vec("ft_left_torque", "Nm", m.ft_left_torque);
  r.integer("ft_left_valid", "-", m.ft_left_valid);
  r.vec("ft_right_force", "N", m.ft_right_force);
  r.vec("ft_right_torque", "Nm", m.ft_right_torque);
  r.integer("ft_right_valid", "-", m.ft_right_valid);
  r.quat("imu_orientation", m.imu_orientation_wxyz);
  r.vec("imu_angular_velocity", "rad/s", m.imu_angular_velocity);
  r.vec("imu_linear_acceleration", "m/s^2", m.imu_linear_acceleration);
  r.integer("imu_valid", "-", m.imu_valid);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::joint_command_t& m, const std::vector<std::string>& joints) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.integer("mode", "-", m.mode);
  for (int i = 0; i < m.num_joints; ++i) r.num("position." + joints[static_cast<size_t>(i)], "rad", m.position[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("velocity_ff." + joints[static_cast<size_t>(i)], "rad/s", m.velocity_ff[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("torque_ff." + joints[static_cast<size_t>(i)], "Nm", m.torque_ff[static_cast<size_t>(i)]);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::stabilizer_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.integer("active", "-", m.active);
  r.integer("phase", "-", m.phase);
  r.vec("support_min_world", "m", m.support_min_world);
  r.vec("support_max_world", "m", m.support_max_world);
  r.vec("com_ref_world", "m", m.com_ref_world);
  r.vec("com_vel_ref_world", "m/s", m.com_vel_ref_world);
  r.vec("com_measured_world", "m", m.com_measured_world);
  r.vec("com_vel_measured_world", "m/s", m.com_vel_measured_world);
  r.vec("zmp_ref_world", "m", m.zmp_ref_world);
  r.vec("zmp_measured_world", "m", m.zmp_measured_world);
  r.integer("zmp_measured_valid", "-", m.zmp_measured_valid);
  r.num("ground_height_world", "m", m.ground_height_world);
  r.vec("com_error", "m", m.com_error);
  r.vec("integral", "m s", m.integral);
  r.vec("zmp_control_world", "m", m.zmp_control_world);
  r.integer("zmp_com_status", "-", m.zmp_com_status);
  r.vec("zmp_feasible_world", "m", m.zmp_feasible_world);
  r.vec("net_force_ref_world", "N", m.net_force_ref_world);
  r.vec("net_force_measured_world", "N", m.net_force_measured_world);
  r.integer("distribution_flags", "-", m.distribution_flags);
  r.sides("contact_phase", "-", m.contact_phase);
  r.sides("contact_detected", "-", m.contact_detected);
  r.perSide("force_ref_world", "N", m.force_ref_world);
  r.perSide("force_measured_world", "N", m.force_measured_world);
  r.perSide("cop_ref_world", "m", m.cop_ref_world);
  r.perSide("cop_measured_world", "m", m.cop_measured_world);
  r.sides("cop_measured_valid", "-", m.cop_measured_valid);
  r.sides("weight_ratio", "-", m.weight_ratio);
  r.perSide6("wrench_ref_sole", m.wrench_ref_sole, kWrenchNames, kWrenchUnits);
  r.perSide6("wrench_measured_sole", m.wrench_measured_sole, kWrenchNames, kWrenchUnits);
  r.sides("stiffness_factor", "-", m.stiffness_factor);
  r.perSide6("offset_sole", m.offset_sole, kOffsetNames, kOffsetUnits);
  r.perSide6("offset_rate_sole", m.offset_rate_sole, kOffsetNames, kRateUnits);
  r.sides("offset_limited", "-", m.offset_limited);
  r.sides("rate_limited", "-", m.rate_limited);
  r.sides("admittance_status", "-", m.admittance_status);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::controller_status_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.integer("state", "-", m.state);
  r.integer("safety_event", "-", m.safety_event);
  r.num("tilt_deg", "deg", m.tilt_deg);
  r.num("com_support_distance", "m", m.com_support_distance_m);
  r.integer("steps_completed", "-", m.steps_completed);
  r.integer("walk_finished", "-", m.walk_finished);
  r.integer("step_index", "-", m.step_index);
  r.integer("pending_steps", "-", m.pending_steps);
  r.num("reference_time", "s", m.reference_time_s);
  r.integer("swinging", "-", m.swinging);
  r.integer("swing_side", "-", m.swing_side);
  r.num("swing_progress", "-", m.swing_progress);
  r.integer("ik_flags", "-", m.ik_flags);
  r.integer("ik_iterations", "-", m.ik_iterations);
  r.integer("ik_factorizations", "-", m.ik_factorizations);
  r.sides("ik_sole_position_error", "m", m.ik_sole_position_error_m);
  r.sides("ik_sole_orientation_error", "rad", m.ik_sole_orientation_error_rad);
  r.num("ik_com_error", "m", m.ik_com_error_m);
  r.num("ik_torso_orientation_error", "rad", m.ik_torso_orientation_error_rad);
  r.num("ik_pelvis_orientation_error", "rad", m.ik_pelvis_orientation_error_rad);
  r.num("ik_posture_error_rms", "rad", m.ik_posture_error_rms_rad);
  r.num("ik_cost", "-", m.ik_cost);
  r.perSide("sole_target_position_world", "m", m.sole_target_position_world);
  r.perSide("sole_target_orientation", "-", m.sole_target_orientation_wxyz, kQuat);
  r.integer("has_estimate", "-", m.has_estimate);
  r.integer("kinematics_valid", "-", m.kinematics_valid);
  r.integer("imu_valid", "-", m.imu_valid);
  r.integer("zmp_valid", "-", m.zmp_valid);
  r.integer("contact_mismatch", "-", m.contact_mismatch);
  r.integer("anchor_fallback", "-", m.anchor_fallback);
  r.sides("ft_valid", "-", m.ft_valid);
  r.sides("anchor", "-", m.anchor);
  r.vec("base_position_world", "m", m.base_position_world);
  r.quat("base_orientation", m.base_orientation_wxyz);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::loop_timing_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.num("period", "us", m.period_us);
  r.integer("duration_measured", "-", m.duration_measured);
  r.num("tick_duration", "us", m.tick_duration_us);
  r.num("max_tick_duration", "us", m.max_tick_duration_us);
  r.integer("overruns", "-", m.overruns);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::sim_truth_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.vec("base_position_world", "m", m.base_position_world);
  r.quat("base_orientation", m.base_orientation_wxyz);
  r.vec("base_linear_velocity_world", "m/s", m.base_linear_velocity_world);
  r.vec("base_angular_velocity_world", "rad/s", m.base_angular_velocity_world);
  r.vec("com_position_world", "m", m.com_position_world);
  r.vec("com_velocity_world", "m/s", m.com_velocity_world);
  r.perSide("sole_position_world", "m", m.sole_position_world);
  r.perSide("sole_orientation", "-", m.sole_orientation_wxyz, kQuat);
  r.perSide("contact_force_world", "N", m.contact_force_world);
  r.sides("contact_count", "-", m.contact_count);
  r.sides("sole_mean_compression", "m", m.sole_mean_compression_m);
  r.sides("sole_max_compression", "m", m.sole_max_compression_m);
  r.sides("pads_in_contact", "-", m.pads_in_contact);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::can_status_t& m, const std::vector<std::string>& joints) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  for (int b = 0; b < m.num_buses; ++b) {
    const std::string p = "bus" + std::to_string(b) + ".";
    r.integer(p + "tx_frames", "-", m.tx_frames[b]);
    r.integer(p + "tx_dropped", "-", m.tx_dropped[b]);
    r.integer(p + "tx_failed", "-", m.tx_failed[b]);
    r.integer(p + "rx_frames", "-", m.rx_frames[b]);
    r.integer(p + "rx_unknown", "-", m.rx_unknown[b]);
    r.integer(p + "rx_failed", "-", m.rx_failed[b]);
    r.integer(p + "error_frames", "-", m.error_frames[b]);
    r.integer(p + "bus_off_events", "-", m.bus_off_events[b]);
    r.integer(p + "restarts", "-", m.restarts[b]);
    r.integer(p + "bus_off", "-", m.bus_off[b] ? 1 : 0);
  }
  for (int j = 0; j < m.num_joints; ++j) {
    const std::string p = (static_cast<size_t>(j) < joints.size() ? joints[static_cast<size_t>(j)]
                                                                  : "joint" + std::to_string(j)) + ".";
    r.integer(p + "joint_status", "-", m.joint_status[j]);
    r.integer(p + "servo_state", "-", m.servo_state[j]);
    r.integer(p + "fault_bits", "-", m.fault_bits[j]);
    r.integer(p + "fault_code", "-", m.fault_code[j]);
    r.integer(p + "motor_temperature", "degC", m.motor_temperature_C[j]);
    r.num(p + "supply_voltage", "V", m.supply_voltage_V[j]);
    r.integer(p + "feedback_frames", "-", m.feedback_frames[j]);
    r.integer(p + "bad_crc", "-", m.bad_crc[j]);
    r.integer(p + "bad_length", "-", m.bad_length[j]);
    r.integer(p + "bad_id", "-", m.bad_id[j]);
    r.integer(p + "bad_field", "-", m.bad_field[j]);
    r.integer(p + "duplicates", "-", m.duplicates[j]);
    r.integer(p + "late", "-", m.late[j]);
    r.integer(p + "slow_gaps", "-", m.slow_gaps[j]);
    r.integer(p + "stale_events", "-", m.stale_events[j]);
    r.integer(p + "saturated_commands", "-", m.saturated_commands[j]);
  }
}

class CsvExporter final : public TelemetryLogVisitor {
 public:
  explicit CsvExporter(std::filesystem::path dir) : dir_(std::move(dir)) {}

  void onMetadata(int64_t, const softwalk_lcm::log_metadata_t& m) override {
    joints_ = m.joint_names;
    std::ofstream out(dir_ / "metadata.txt");
    out << "format_version: " << m.format_version << "\nsoftwalk_version: " << m.softwalk_version
        << "\ngit_hash: " << m.git_hash << "\nscenario_name: " << m.scenario_name
        << "\nseed: " << m.seed << "\nsimulated: " << (m.simulated ? "true" : "false")
        << "\ncontrol_period_s: " << m.control_period_s
        << "\nsole_half_length_m: " << m.sole_half_length_m
        << "\nsole_half_width_m: " << m.sole_half_width_m << "\njoint_names:";
    for (const std::string& j : m.joint_names) out << " " << j;
    out << "\nchannels:\n";
    for (size_t i = 0; i < m.channels.size(); ++i) {
      out << "  " << m.channels[i] << " " << m.type_names[i] << " " << hex(m.type_hashes[i]) << "\n";
    }
    out << "config_text: |\n";
    std::istringstream lines(m.config_text);
    for (std::string line; std::getline(lines, line);) out << "  " << line << "\n";
    if (!out) fail("metadata.txt");
  }
  void onRobotState(int64_t ts, const softwalk_lcm::robot_state_t& m) override {
    row(LogChannel::RobotState, "robot_state.csv", ts, m);
  }
  void onCommand(LogChannel c, int64_t ts, const softwalk_lcm::joint_command_t& m) override {
    row(c, c == LogChannel::CommandDesired ? "command_desired.csv" : "command_applied.csv", ts, m);
  }
  void onStabilizer(int64_t ts, const softwalk_lcm::stabilizer_t& m) override {
    row(LogChannel::Stabilizer, "stabilizer.csv", ts, m);
  }
  void onControllerStatus(int64_t ts, const softwalk_lcm::controller_status_t& m) override {
    row(LogChannel::ControllerStatus, "controller_status.csv", ts, m);
  }
  void onLoopTiming(int64_t ts, const softwalk_lcm::loop_timing_t& m) override {
    row(LogChannel::LoopTiming, "loop_timing.csv", ts, m);
  }
  void onSimTruth(int64_t ts, const softwalk_lcm::sim_truth_t& m) override {
    row(LogChannel::SimTruth, "sim_truth.csv", ts, m);
  }
  void onCanStatus(int64_t ts, const softwalk_lcm::can_status_t& m) override {
    row(LogChannel::CanStatus, "can_status.csv", ts, m);
  }

  bool close() {
    for (auto& f : files_) {
      if (f.is_open()) {
        f.close();
        if (f.fail()) write_error_ = true;
      }
    }
    return !write_error_;
  }
  const std::string& failedFile() const { return failed_file_; }

 private:
  template <class Msg>
  void row(LogChannel c, const char* file, int64_t ts, const Msg& m) {
    std::ofstream& out = files_[static_cast<size_t>(channelIndex(c))];
    const bool first = !out.is_open();
    Row r(first);
    columns(r, ts, m, joints_);
    if (first) {
      out.open(dir_ / file);
      out << r.header() << "\n";
    }
    out << r.values() << "\n";
    if (!out) fail(file);
  }
  void fail(const std::string& file) {
    write_error_ = true;
    if (failed_file_.empty()) failed_file_ = (dir_ / file).string();
  }

  std::filesystem::path dir_;
  std::vector<std::string> joints_;
  std::array<std::ofstream, kNumLogChannels> files_;
  bool write_error_ = false;
  std::string failed_file_;
};

}  // namespace

LogReadResult exportTelemetryCsv(const std::string& log_path, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    LogReadResult r;
    r.status = LogReadStatus::CannotOpen;
    r.message = dir + ": cannot create the directory: " + ec.message();
    return r;
  }
  CsvExporter exporter{std::filesystem::path(dir)};
  LogReadResult r = readTelemetryLog(log_path, exporter);
  if (!exporter.close() && r.status == LogReadStatus::Ok) {
    r.status = LogReadStatus::CannotOpen;
    r.message = exporter.failedFile() + ": cannot write";
  }
  return r;
}

}  // namespace softwalk::sim
