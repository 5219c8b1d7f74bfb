// libFuzzer target over everything that decodes softwalk telemetry from outside: the
// validating log reader (readTelemetryLog) and the per-channel payload check in front of
// lcm-gen's decoders (checkPayload, then decode). Build and run: tools/fuzz/build.sh.
//
// Input layout: the first byte selects the mode.
//   byte 0 <  0x80  one payload on channel (byte 0 % kNumLogChannels); the rest is the
//                   payload. Oracle: when checkPayload() accepts it, the lcm-gen decoder
//                   must decode exactly that many bytes without throwing, and re-encoding
//                   must give the same bytes back.
//   byte 0 >= 0x80  the rest is a whole file handed to readTelemetryLog() (the real path
//                   of softwalk-log-export and softwalk-plot). It must return, whatever
//                   the bytes, and its counts must add up.
// Any crash, sanitizer report, uncaught exception, leak or oracle failure is a bug.
#include "softwalk/telemetry/telemetry_reader.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

using namespace softwalk::sim;

[[noreturn]] void oracleFailed(const char* what) {
  std::fprintf(stderr, "fuzz_telemetry_log: %s\n", what);
  std::abort();
}

/// `exact`: re-encoding must give the same bytes back. Not for log_metadata_t: lcm-gen
/// decodes a string with an embedded NUL whole but encodes it up to the NUL (c_str()), so
/// such a payload legitimately re-encodes shorter.
template <class Msg>
void decodeAccepted(const uint8_t* data, size_t size, bool exact = true) {
  Msg msg;
  int used = -1;
  try {
    used = msg.decode(data, 0, static_cast<int>(size));
  } catch (...) {
    oracleFailed("checkPayload accepted a payload the decoder throws on");
  }
  if (used != static_cast<int>(size)) {
    oracleFailed("checkPayload accepted a payload the decoder does not consume exactly");
  }
  const int encoded_size = msg.getEncodedSize();
  if (encoded_size > static_cast<int>(size)) oracleFailed("re-encoding is larger than the payload");
  if (!exact) return;
  if (encoded_size != static_cast<int>(size)) oracleFailed("re-encoded size differs");
  std::vector<uint8_t> again(size);
  if (msg.encode(again.data(), 0, static_cast<int>(size)) != static_cast<int>(size) ||
      !std::equal(again.begin(), again.end(), data)) {
    oracleFailed("re-encoding an accepted payload gives other bytes");
  }
}

void payloadMode(LogChannel channel, const uint8_t* data, size_t size) {
  const PayloadCheck check = checkPayload(channel, data, static_cast<int64_t>(size));
  if (check != PayloadCheck::Ok) return;
  using namespace softwalk_lcm;
  switch (channel) {
    case LogChannel::RobotState: decodeAccepted<robot_state_t>(data, size); break;
    case LogChannel::CommandDesired:
    case LogChannel::CommandApplied: decodeAccepted<joint_command_t>(data, size); break;
    case LogChannel::Stabilizer: decodeAccepted<stabilizer_t>(data, size); break;
    case LogChannel::ControllerStatus: decodeAccepted<controller_status_t>(data, size); break;
    case LogChannel::LoopTiming: decodeAccepted<loop_timing_t>(data, size); break;
    case LogChannel::SimTruth: decodeAccepted<sim_truth_t>(data, size); break;
    case LogChannel::Metadata: decodeAccepted<log_metadata_t>(data, size, false); break;
    case LogChannel::CanStatus: decodeAccepted<can_status_t>(data, size); break;
  }
}

/// Touches what a tool would read, so that a bad decode shows under ASan.
class Touch final : public TelemetryLogVisitor {
 public:
  double sum = 0.0;
  void onMetadata(int64_t, const softwalk_lcm::log_metadata_t& m) override {
    for (const auto& j : m.joint_names) sum += static_cast<double>(j.size());
    sum += static_cast<double>(m.config_text.size());
  }
  void onRobotState(int64_t, const softwalk_lcm::robot_state_t& m) override {
    for (int i = 0; i < m.num_joints; ++i) sum += m.joint_position[static_cast<size_t>(i)];
  }
  void onCommand(LogChannel, int64_t, const softwalk_lcm::joint_command_t& m) override {
    for (int i = 0; i < m.num_joints; ++i) sum += m.torque_ff[static_cast<size_t>(i)];
  }
  void onStabilizer(int64_t, const softwalk_lcm::stabilizer_t& m) override { sum += m.zmp_ref_world[0]; }
};

void logMode(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/softwalk_fuzz_" + std::to_string(::getpid()) + ".lcmlog";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return;
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  Touch touch;
  const LogReadResult r = readTelemetryLog(path, touch);
  int64_t by_channel = 0;
  for (int64_t n : r.per_channel) by_channel += n;
  if (by_channel != r.decoded) oracleFailed("per-channel counts do not add up to decoded");
  if (r.decoded > r.events) oracleFailed("more events decoded than found");
  if (r.ok() != (r.status == LogReadStatus::Ok)) oracleFailed("ok() disagrees with status");
  if (!r.ok() && r.message.empty()) oracleFailed("a failed read without a message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  if (data[0] < 0x80) {
    payloadMode(static_cast<LogChannel>(data[0] % kNumLogChannels), data + 1, size - 1);
  } else {
    logMode(data + 1, size - 1);
  }
  return 0;
}
