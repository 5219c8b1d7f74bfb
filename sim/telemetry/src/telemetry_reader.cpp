#include "softwalk/telemetry/telemetry_reader.hpp"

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

// An LCM log event on disk: marker, event number, timestamp, channel length, data length,
// channel, data (lcm eventlog format, big-endian).
constexpr uint8_t kLcmEventMarker[4] = {0xED, 0xA1, 0xDA, 0x01};
constexpr int64_t kEventHeaderBytes = 4 + 8 + 8 + 4 + 4;

// Bounds of the metadata's arrays and strings (a reader refuses more before decoding).
constexpr int32_t kMaxLogChannels = 256;
constexpr int64_t kMaxNameBytes = 4096;            ///< joint, channel, type names, version
constexpr int64_t kMaxConfigTextBytes = 16 << 20;  ///< the configuration text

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

}  // namespace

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
  const LogChannelInfo& info = logChannels()[static_cast<size_t>(channel)];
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
             fingerprintHex(meta.type_hashes[si]) + "); this build reads " + info->type_name + " (fingerprint " +
             fingerprintHex(info->type_hash) + "): a different version of the type, see lcmtypes/README.md";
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
      ++r.per_channel[static_cast<size_t>(LogChannel::Metadata)];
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
    ++r.per_channel[static_cast<size_t>(info->channel)];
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

}  // namespace softwalk::sim
