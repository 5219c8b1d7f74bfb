// Codec of the servo protocol; hal/can/PROTOCOL.md gives every byte position used here.
#include "softwalk/hal/can/protocol.hpp"

#include <cmath>
#include <cstring>

namespace softwalk::hal::can {
namespace {

constexpr uint8_t kFrameLength = 8;
constexpr size_t kCrcIndex = 7;  // every 8-byte frame carries its CRC in byte 7
constexpr uint8_t kSyncLength = 2;
constexpr double kOrientationLsb = 1.0 / 32768.0;

// ---- little-endian packing -------------------------------------------------------------
void putU16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFu);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void putI16(uint8_t* p, int16_t v) { putU16(p, static_cast<uint16_t>(v)); }
void putU32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>((v >> (8 * i)) & 0xFFu);
}
void putI32(uint8_t* p, int32_t v) { putU32(p, static_cast<uint32_t>(v)); }
uint16_t getU16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
int16_t getI16(const uint8_t* p) { return static_cast<int16_t>(getU16(p)); }
uint32_t getU32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}
int32_t getI32(const uint8_t* p) { return static_cast<int32_t>(getU32(p)); }

// ---- quantisation: round half away from zero, then range rules -------------------------
enum class Quant : uint8_t { Ok, Clipped, NotFinite, OutOfRange };

// Symmetric int16 field, clipped to +-32767 (-32768 is reserved and never produced).
Quant quantI16(double value, double lsb, int16_t& raw) {
  if (!std::isfinite(value)) return Quant::NotFinite;
  const double r = std::round(value / lsb);
  if (r > 32767.0) { raw = 32767; return Quant::Clipped; }
  if (r < -32767.0) { raw = -32767; return Quant::Clipped; }
  raw = static_cast<int16_t>(r);
  return Quant::Ok;
}

// Symmetric int32 field, never clipped: outside +-(2^31 - 1) is an error.
Quant quantI32(double value, double lsb, int32_t& raw) {
  if (!std::isfinite(value)) return Quant::NotFinite;
  const double r = std::round(value / lsb);
  if (r > 2147483647.0 || r < -2147483647.0) return Quant::OutOfRange;
  raw = static_cast<int32_t>(r);
  return Quant::Ok;
}

void clearFrame(CanFrame& frame) {
  frame.id = 0;
  frame.dlc = 0;
  std::memset(frame.data, 0, sizeof(frame.data));
}

Status startFrame(uint32_t function_code, uint8_t node, CanFrame& frame) {
  clearFrame(frame);
  if (!validNode(node)) return Status::BadId;
  frame.id = function_code + node;
  return Status::Ok;
}

void sealFrame(CanFrame& frame) {
  frame.dlc = kFrameLength;
  frame.data[kCrcIndex] = frameCrc(frame.id, frame.data, kCrcIndex);
}

// ID, then length, then CRC: the order a receiver can afford to check them in.
Status checkFrame(const CanFrame& frame, uint32_t expected_id) {
  if (frame.id != expected_id) return Status::BadId;
  if (frame.dlc != kFrameLength) return Status::BadLength;
  if (frameCrc(frame.id, frame.data, kCrcIndex) != frame.data[kCrcIndex]) return Status::BadCrc;
  return Status::Ok;
}

Status checkNodeFrame(const CanFrame& frame, uint32_t function_code, uint8_t node) {
  if (!validNode(node)) return Status::BadId;
  return checkFrame(frame, function_code + node);
}

bool validServoState(uint8_t v) { return v <= static_cast<uint8_t>(ServoState::Fault); }

// Saturating add of one status into an encoder's running result.
Status worst(Status a, Quant q) {
  switch (q) {
    case Quant::Ok: return a;
    case Quant::Clipped: return a == Status::Ok ? Status::Saturated : a;
    case Quant::NotFinite: return Status::NotFinite;
    case Quant::OutOfRange: return Status::OutOfRange;
  }
  return Status::OutOfRange;
}

Status failEncode(Status s, CanFrame& frame) {
  clearFrame(frame);
  return s;
}

}  // namespace

const char* toString(Status status) {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::Saturated: return "saturated";
    case Status::NotFinite: return "not_finite";
    case Status::OutOfRange: return "out_of_range";
    case Status::BadCrc: return "bad_crc";
    case Status::BadLength: return "bad_length";
    case Status::BadId: return "bad_id";
    case Status::BadField: return "bad_field";
    case Status::CounterGap: return "counter_gap";
    case Status::Duplicate: return "duplicate";
  }
  return "unknown";
}

const char* toString(ServoState state) {
  switch (state) {
    case ServoState::Off: return "off";
    case ServoState::Ready: return "ready";
    case ServoState::Position: return "position";
    case ServoState::DampedHold: return "damped_hold";
    case ServoState::ZeroTorqueDamping: return "zero_torque_damping";
    case ServoState::TimeoutHold: return "timeout_hold";
    case ServoState::EStopHold: return "estop_hold";
    case ServoState::Fault: return "fault";
  }
  return "unknown";
}

FrameKind classify(uint32_t id, uint8_t& node) {
  node = 0;
  if (id > 0x7FFu) return FrameKind::Unknown;
  if (id == kIdEStop) return FrameKind::EStop;
  if (id == kIdSync) return FrameKind::Sync;
  const uint32_t function_code = id & 0x780u;
  const uint32_t n = id & 0x07Fu;
  if (n == 0) return FrameKind::Unknown;
  FrameKind kind = FrameKind::Unknown;
  switch (function_code) {
    case kFnCommand: kind = FrameKind::Command; break;
    case kFnFeedback: kind = FrameKind::Feedback; break;
    case kFnSensorA: kind = FrameKind::SensorA; break;
    case kFnSlowFeedback: kind = FrameKind::SlowFeedback; break;
    case kFnSensorB: kind = FrameKind::SensorB; break;
    case kFnSensorC: kind = FrameKind::SensorC; break;
    case kFnConfigResponse: kind = FrameKind::ConfigResponse; break;
    case kFnConfigRequest: kind = FrameKind::ConfigRequest; break;
    case kFnHeartbeat: kind = FrameKind::Heartbeat; break;
    default: return FrameKind::Unknown;
  }
  node = static_cast<uint8_t>(n);
  return kind;
}

// ---- CRC -------------------------------------------------------------------------------
namespace {
uint8_t crcUpdate(uint8_t crc, uint8_t byte) {
  crc = static_cast<uint8_t>(crc ^ byte);
  for (int bit = 0; bit < 8; ++bit) {
    crc = (crc & 0x80u) ? static_cast<uint8_t>((crc << 1) ^ 0x1Du) : static_cast<uint8_t>(crc << 1);
  }
  return crc;
}
}  // namespace

uint8_t crc8SaeJ1850(const uint8_t* bytes, size_t count) {
  uint8_t crc = 0xFF;
  for (size_t i = 0; i < count; ++i) crc = crcUpdate(crc, bytes[i]);
  return static_cast<uint8_t>(crc ^ 0xFFu);
}

uint8_t frameCrc(uint32_t id, const uint8_t* payload, size_t count) {
  // The 11-bit ID is the implicit data ID (AUTOSAR E2E idea): a frame that reaches the
  // wrong node, or is read as another frame type, fails the check.
  uint8_t crc = 0xFF;
  crc = crcUpdate(crc, static_cast<uint8_t>(id & 0xFFu));
  crc = crcUpdate(crc, static_cast<uint8_t>((id >> 8) & 0x07u));
  for (size_t i = 0; i < count; ++i) crc = crcUpdate(crc, payload[i]);
  return static_cast<uint8_t>(crc ^ 0xFFu);
}

// ---- counter ---------------------------------------------------------------------------
Status CounterTracker::accept(uint8_t counter) {
  if (counter >= kCounterModulus) return Status::BadField;
  if (!synced_) {
    synced_ = true;
    last_ = counter;
    ++accepted_;
    return Status::Ok;
  }
  const uint8_t d = counterDistance(last_, counter);
  if (d == 0) {
    ++duplicates_;
    return Status::Duplicate;
  }
  last_ = counter;
  ++accepted_;
  if (d == 1) return Status::Ok;
  ++gaps_;
  lost_ += static_cast<uint32_t>(d - 1);
  return Status::CounterGap;
}

// ---- cyclic command --------------------------------------------------------------------
Status encodeCommand(uint8_t node, const CyclicCommand& command, CanFrame& frame) {
  Status s = startFrame(kFnCommand, node, frame);
  if (s != Status::Ok) return s;
  if (command.counter >= kCounterModulus) return failEncode(Status::BadField, frame);
  const auto mode = static_cast<uint8_t>(command.mode);
  if (mode > static_cast<uint8_t>(CommandMode::Off)) return failEncode(Status::BadField, frame);

  int32_t q_raw = kPositionReserved;
  int16_t tau_raw = 0;
  if (command.mode == CommandMode::Position) {
    // Both inputs are checked even when one is ignored: a NaN upstream is a bug to report.
    if (!command.hold_current_position) {
      s = worst(s, quantI32(command.position_rad, kPositionLsbRad, q_raw));
    } else if (std::isnan(command.position_rad)) {
      s = Status::NotFinite;
    }
    s = worst(s, quantI16(command.torque_ff_Nm, kTorqueLsbNm, tau_raw));
    if (command.hold_current_position) q_raw = kPositionReserved;
    if (!frameWritten(s)) return failEncode(s, frame);
  }
  putI32(frame.data + 0, q_raw);
  putI16(frame.data + 4, tau_raw);
  frame.data[6] = static_cast<uint8_t>((command.counter << 4) | (mode << 1));
  sealFrame(frame);
  return s;
}

Status decodeCommand(const CanFrame& frame, uint8_t node, CyclicCommand& command) {
  const Status s = checkNodeFrame(frame, kFnCommand, node);
  if (s != Status::Ok) return s;
  const int32_t q_raw = getI32(frame.data + 0);
  const int16_t tau_raw = getI16(frame.data + 4);
  const uint8_t b6 = frame.data[6];
  const uint8_t counter = static_cast<uint8_t>(b6 >> 4);
  const uint8_t mode = static_cast<uint8_t>((b6 >> 1) & 0x07u);
  if (counter >= kCounterModulus || (b6 & 0x01u) != 0) return Status::BadField;
  if (mode > static_cast<uint8_t>(CommandMode::Off)) return Status::BadField;
  if (tau_raw == kInt16Reserved) return Status::BadField;
  const auto m = static_cast<CommandMode>(mode);
  if (m != CommandMode::Position && (q_raw != kPositionReserved || tau_raw != 0)) {
    return Status::BadField;
  }
  command.mode = m;
  command.counter = counter;
  command.hold_current_position = (m == CommandMode::Position && q_raw == kPositionReserved);
  command.position_rad = (q_raw == kPositionReserved) ? 0.0 : q_raw * kPositionLsbRad;
  command.torque_ff_Nm = tau_raw * kTorqueLsbNm;
  return Status::Ok;
}

// ---- cyclic feedback -------------------------------------------------------------------
Status encodeFeedback(uint8_t node, const CyclicFeedback& feedback, CanFrame& frame) {
  Status s = startFrame(kFnFeedback, node, frame);
  if (s != Status::Ok) return s;
  if (feedback.command_echo > kCounterNone) return failEncode(Status::BadField, frame);
  if (!validServoState(static_cast<uint8_t>(feedback.state))) {
    return failEncode(Status::BadField, frame);
  }
  int32_t q_raw = kPositionReserved;
  int16_t dq_raw = kInt16Reserved;
  if (feedback.position_valid) s = worst(s, quantI32(feedback.position_rad, kPositionLsbRad, q_raw));
  if (feedback.velocity_valid) {
    s = worst(s, quantI16(feedback.velocity_rad_s, kVelocityLsbRadPerS, dq_raw));
  }
  if (!frameWritten(s)) return failEncode(s, frame);
  putI32(frame.data + 0, q_raw);
  putI16(frame.data + 4, dq_raw);
  frame.data[6] = static_cast<uint8_t>((feedback.command_echo << 4) |
                                       static_cast<uint8_t>(feedback.state));
  sealFrame(frame);
  return s;
}

Status decodeFeedback(const CanFrame& frame, uint8_t node, CyclicFeedback& feedback) {
  const Status s = checkNodeFrame(frame, kFnFeedback, node);
  if (s != Status::Ok) return s;
  const uint8_t state = frame.data[6] & 0x0Fu;
  if (!validServoState(state)) return Status::BadField;
  const int32_t q_raw = getI32(frame.data + 0);
  const int16_t dq_raw = getI16(frame.data + 4);
  feedback.position_valid = q_raw != kPositionReserved;
  feedback.position_rad = feedback.position_valid ? q_raw * kPositionLsbRad : 0.0;
  feedback.velocity_valid = dq_raw != kInt16Reserved;
  feedback.velocity_rad_s = feedback.velocity_valid ? dq_raw * kVelocityLsbRadPerS : 0.0;
  feedback.command_echo = static_cast<uint8_t>(frame.data[6] >> 4);
  feedback.state = static_cast<ServoState>(state);
  return Status::Ok;
}

// ---- slow feedback ---------------------------------------------------------------------
namespace {
Quant quantTemperature(int value_C, int8_t& raw) {
  if (value_C == kTemperatureUnavailable) { raw = kTemperatureUnavailable; return Quant::Ok; }
  if (value_C > 127) { raw = 127; return Quant::Clipped; }
  if (value_C < -127) { raw = -127; return Quant::Clipped; }
  raw = static_cast<int8_t>(value_C);
  return Quant::Ok;
}
}  // namespace

Status encodeSlowFeedback(uint8_t node, const SlowFeedback& slow, CanFrame& frame) {
  Status s = startFrame(kFnSlowFeedback, node, frame);
  if (s != Status::Ok) return s;
  if (slow.counter >= kCounterModulus || !validServoState(static_cast<uint8_t>(slow.state))) {
    return failEncode(Status::BadField, frame);
  }
  int16_t tau_raw = kInt16Reserved;
  if (slow.torque_valid) s = worst(s, quantI16(slow.torque_Nm, kTorqueLsbNm, tau_raw));
  int8_t motor_raw = 0;
  int8_t driver_raw = 0;
  s = worst(s, quantTemperature(slow.motor_temperature_C, motor_raw));
  s = worst(s, quantTemperature(slow.driver_temperature_C, driver_raw));
  uint8_t volt_raw = 0;
  if (!std::isfinite(slow.supply_voltage_V)) {
    s = Status::NotFinite;
  } else {
    const double r = std::round(slow.supply_voltage_V / kSupplyLsbV);
    if (r > 255.0) { volt_raw = 255; s = worst(s, Quant::Clipped); }
    else if (r < 0.0) { volt_raw = 0; s = worst(s, Quant::Clipped); }
    else { volt_raw = static_cast<uint8_t>(r); }
  }
  if (!frameWritten(s)) return failEncode(s, frame);
  putI16(frame.data + 0, tau_raw);
  frame.data[2] = static_cast<uint8_t>(motor_raw);
  frame.data[3] = static_cast<uint8_t>(driver_raw);
  frame.data[4] = slow.fault_bits;
  frame.data[5] = volt_raw;
  frame.data[6] = static_cast<uint8_t>((slow.counter << 4) | static_cast<uint8_t>(slow.state));
  sealFrame(frame);
  return s;
}

Status decodeSlowFeedback(const CanFrame& frame, uint8_t node, SlowFeedback& slow) {
  const Status s = checkNodeFrame(frame, kFnSlowFeedback, node);
  if (s != Status::Ok) return s;
  const uint8_t counter = static_cast<uint8_t>(frame.data[6] >> 4);
  const uint8_t state = frame.data[6] & 0x0Fu;
  if (counter >= kCounterModulus || !validServoState(state)) return Status::BadField;
  const int16_t tau_raw = getI16(frame.data + 0);
  slow.torque_valid = tau_raw != kInt16Reserved;
  slow.torque_Nm = slow.torque_valid ? tau_raw * kTorqueLsbNm : 0.0;
  slow.motor_temperature_C = static_cast<int8_t>(frame.data[2]);
  slow.driver_temperature_C = static_cast<int8_t>(frame.data[3]);
  slow.fault_bits = frame.data[4];
  slow.supply_voltage_V = frame.data[5] * kSupplyLsbV;
  slow.counter = counter;
  slow.state = static_cast<ServoState>(state);
  return Status::Ok;
}

// ---- heartbeat -------------------------------------------------------------------------
Status encodeHeartbeat(uint8_t node, const Heartbeat& heartbeat, CanFrame& frame) {
  const Status s = startFrame(kFnHeartbeat, node, frame);
  if (s != Status::Ok) return s;
  if (!validServoState(static_cast<uint8_t>(heartbeat.state))) {
    return failEncode(Status::BadField, frame);
  }
  frame.data[0] = static_cast<uint8_t>(heartbeat.state);
  putU16(frame.data + 1, heartbeat.fault_code);
  frame.data[3] = heartbeat.protocol_version;
  const uint32_t uptime = heartbeat.uptime_10ms & 0xFFFFFFu;  // wraps by definition
  frame.data[4] = static_cast<uint8_t>(uptime & 0xFFu);
  frame.data[5] = static_cast<uint8_t>((uptime >> 8) & 0xFFu);
  frame.data[6] = static_cast<uint8_t>((uptime >> 16) & 0xFFu);
  sealFrame(frame);
  return Status::Ok;
}

Status decodeHeartbeat(const CanFrame& frame, uint8_t node, Heartbeat& heartbeat) {
  const Status s = checkNodeFrame(frame, kFnHeartbeat, node);
  if (s != Status::Ok) return s;
  if ((frame.data[0] & 0xF0u) != 0 || !validServoState(frame.data[0])) return Status::BadField;
  heartbeat.state = static_cast<ServoState>(frame.data[0]);
  heartbeat.fault_code = getU16(frame.data + 1);
  heartbeat.protocol_version = frame.data[3];
  heartbeat.uptime_10ms = static_cast<uint32_t>(frame.data[4]) |
                          (static_cast<uint32_t>(frame.data[5]) << 8) |
                          (static_cast<uint32_t>(frame.data[6]) << 16);
  return Status::Ok;
}

// ---- e-stop and SYNC -------------------------------------------------------------------
Status encodeEStop(const EStop& estop, CanFrame& frame) {
  clearFrame(frame);
  const auto action = static_cast<uint8_t>(estop.action);
  if (action < 1 || action > 3 || estop.counter >= kCounterModulus) {
    return Status::BadField;
  }
  frame.id = kIdEStop;
  frame.data[0] = action;
  frame.data[1] = estop.reason;
  frame.data[2] = static_cast<uint8_t>(estop.counter << 4);
  sealFrame(frame);
  return Status::Ok;
}

Status decodeEStop(const CanFrame& frame, EStop& estop) {
  const Status s = checkFrame(frame, kIdEStop);
  if (s != Status::Ok) return s;
  const uint8_t action = frame.data[0];
  const uint8_t counter = static_cast<uint8_t>(frame.data[2] >> 4);
  if (action < 1 || action > 3 || counter >= kCounterModulus || (frame.data[2] & 0x0Fu) != 0 ||
      frame.data[3] != 0 || frame.data[4] != 0 || frame.data[5] != 0 || frame.data[6] != 0) {
    return Status::BadField;
  }
  estop.action = static_cast<EStopAction>(action);
  estop.reason = frame.data[1];
  estop.counter = counter;
  return Status::Ok;
}

Status encodeSync(uint8_t tick, CanFrame& frame) {
  clearFrame(frame);
  frame.id = kIdSync;
  frame.dlc = kSyncLength;
  frame.data[0] = tick;
  frame.data[1] = frameCrc(frame.id, frame.data, 1);
  return Status::Ok;
}

Status decodeSync(const CanFrame& frame, uint8_t& tick) {
  if (frame.id != kIdSync) return Status::BadId;
  if (frame.dlc != kSyncLength) return Status::BadLength;
  if (frameCrc(frame.id, frame.data, 1) != frame.data[1]) return Status::BadCrc;
  tick = frame.data[0];
  return Status::Ok;
}

// ---- configuration ---------------------------------------------------------------------
bool configParamInfo(ConfigParam param, double& lsb, double& min_si, double& max_si) {
  switch (param) {
    case ConfigParam::Kp: lsb = 0.01; min_si = 0.0; max_si = 20000.0; return true;
    case ConfigParam::Kd: lsb = 0.001; min_si = 0.0; max_si = 1000.0; return true;
    case ConfigParam::PositionMin:
    case ConfigParam::PositionMax: lsb = 1e-6; min_si = -7.0; max_si = 7.0; return true;
    case ConfigParam::VelocityLimit: lsb = 1e-6; min_si = 0.0; max_si = 50.0; return true;
    case ConfigParam::TorqueLimit: lsb = 0.01; min_si = 0.0; max_si = 327.67; return true;
    case ConfigParam::WatchdogTimeout: lsb = 1e-6; min_si = 1e-3; max_si = 0.1; return true;
    case ConfigParam::HoldKd: lsb = 0.001; min_si = 0.0; max_si = 1000.0; return true;
    case ConfigParam::SlowFeedbackDivider: lsb = 1.0; min_si = 1.0; max_si = 100.0; return true;
    case ConfigParam::HeartbeatPeriod: lsb = 1e-3; min_si = 0.01; max_si = 1.0; return true;
    case ConfigParam::TrackingErrorLimit: lsb = 1e-6; min_si = 1e-3; max_si = 1.0; return true;
    case ConfigParam::None: break;
  }
  return false;
}

Status makeConfigWrite(ConfigParam param, double value_si, uint8_t transaction,
                       ConfigRequest& request) {
  double lsb = 0.0;
  double min_si = 0.0;
  double max_si = 0.0;
  if (!configParamInfo(param, lsb, min_si, max_si)) return Status::BadField;
  if (!std::isfinite(value_si)) return Status::NotFinite;
  // Range is checked on the rounded value so that the boundary itself is accepted.
  const double r = std::round(value_si / lsb);
  if (r < std::round(min_si / lsb) || r > std::round(max_si / lsb)) return Status::OutOfRange;
  request.op = ConfigOp::Write;
  request.param = param;
  request.transaction = transaction;
  request.value_raw = static_cast<int32_t>(r);
  return Status::Ok;
}

namespace {
bool validOp(uint8_t op) { return op >= 1 && op <= 3; }
bool knownParam(uint8_t p) { return p >= 1 && p <= static_cast<uint8_t>(ConfigParam::TrackingErrorLimit); }

// Which (op, param, value) triples a request may carry.
bool validRequestFields(uint8_t op, uint8_t param, int32_t value) {
  if (!validOp(op)) return false;
  const auto o = static_cast<ConfigOp>(op);
  if (o == ConfigOp::Clear) return param == 0 && value == 0;
  if (!knownParam(param)) return false;
  if (o == ConfigOp::Read) return value == 0;
  return true;
}
}  // namespace

Status encodeConfigRequest(uint8_t node, const ConfigRequest& request, CanFrame& frame) {
  const Status s = startFrame(kFnConfigRequest, node, frame);
  if (s != Status::Ok) return s;
  if (!validRequestFields(static_cast<uint8_t>(request.op), static_cast<uint8_t>(request.param),
                          request.value_raw)) {
    return failEncode(Status::BadField, frame);
  }
  frame.data[0] = static_cast<uint8_t>(request.op);
  frame.data[1] = static_cast<uint8_t>(request.param);
  frame.data[2] = request.transaction;
  putI32(frame.data + 3, request.value_raw);
  sealFrame(frame);
  return Status::Ok;
}

Status decodeConfigRequest(const CanFrame& frame, uint8_t node, ConfigRequest& request) {
  const Status s = checkNodeFrame(frame, kFnConfigRequest, node);
  if (s != Status::Ok) return s;
  const int32_t value = getI32(frame.data + 3);
  if (!validRequestFields(frame.data[0], frame.data[1], value)) return Status::BadField;
  request.op = static_cast<ConfigOp>(frame.data[0]);
  request.param = static_cast<ConfigParam>(frame.data[1]);
  request.transaction = frame.data[2];
  request.value_raw = value;
  return Status::Ok;
}

// A response may name an unknown parameter (the servo rejects what it does not know), but
// its op must be one the host can send.
Status encodeConfigResponse(uint8_t node, const ConfigResponse& response, CanFrame& frame) {
  const Status s = startFrame(kFnConfigResponse, node, frame);
  if (s != Status::Ok) return s;
  const auto op = static_cast<uint8_t>(response.op);
  const auto result = static_cast<uint8_t>(response.result);
  if (!validOp(op) || result > 3) return failEncode(Status::BadField, frame);
  frame.data[0] = static_cast<uint8_t>((result << 6) | op);
  frame.data[1] = static_cast<uint8_t>(response.param);
  frame.data[2] = response.transaction;
  putI32(frame.data + 3, response.value_raw);
  sealFrame(frame);
  return Status::Ok;
}

Status decodeConfigResponse(const CanFrame& frame, uint8_t node, ConfigResponse& response) {
  const Status s = checkNodeFrame(frame, kFnConfigResponse, node);
  if (s != Status::Ok) return s;
  const uint8_t op = frame.data[0] & 0x3Fu;
  if (!validOp(op)) return Status::BadField;
  response.op = static_cast<ConfigOp>(op);
  response.result = static_cast<ConfigResult>(frame.data[0] >> 6);
  response.param = static_cast<ConfigParam>(frame.data[1]);
  response.transaction = frame.data[2];
  response.value_raw = getI32(frame.data + 3);
  return Status::Ok;
}

// ---- sensors ---------------------------------------------------------------------------
uint32_t sensorFunctionCode(SensorQuantity quantity) {
  switch (quantity) {
    case SensorQuantity::Force: return kFnSensorA;
    case SensorQuantity::Torque: return kFnSensorB;
    case SensorQuantity::Orientation: return kFnSensorA;
    case SensorQuantity::AngularVelocity: return kFnSensorB;
    case SensorQuantity::LinearAcceleration: return kFnSensorC;
  }
  return kFnSensorA;
}

double sensorLsb(SensorQuantity quantity) {
  switch (quantity) {
    case SensorQuantity::Force: return 0.1;
    case SensorQuantity::Torque: return 0.01;
    case SensorQuantity::Orientation: return kOrientationLsb;
    case SensorQuantity::AngularVelocity: return 0.001;
    case SensorQuantity::LinearAcceleration: return 0.002;
  }
  return 1.0;
}

namespace {
// Orientation has its own layout (encodeOrientation); the generic path refuses it.
bool validQuantity(SensorQuantity q) {
  return q == SensorQuantity::Force || q == SensorQuantity::Torque ||
         q == SensorQuantity::AngularVelocity || q == SensorQuantity::LinearAcceleration;
}
}  // namespace

Status encodeSensor(uint8_t node, SensorQuantity quantity, const SensorTriple& sample,
                    CanFrame& frame) {
  if (!validQuantity(quantity)) return failEncode(Status::BadField, frame);
  Status s = startFrame(sensorFunctionCode(quantity), node, frame);
  if (s != Status::Ok) return s;
  if (sample.counter >= kCounterModulus || (sample.status & 0xF8u) != 0) {
    return failEncode(Status::BadField, frame);
  }
  const double lsb = sensorLsb(quantity);
  int16_t raw[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i) s = worst(s, quantI16(sample.value[i], lsb, raw[i]));
  if (!frameWritten(s)) return failEncode(s, frame);
  uint8_t status = sample.status;
  if (s == Status::Saturated) status = static_cast<uint8_t>(status | sensor_status::kOverrange);
  for (int i = 0; i < 3; ++i) putI16(frame.data + 2 * i, raw[i]);
  frame.data[6] = static_cast<uint8_t>((sample.counter << 4) | status);
  sealFrame(frame);
  return s;
}

Status decodeSensor(const CanFrame& frame, uint8_t node, SensorQuantity quantity,
                    SensorTriple& sample) {
  if (!validQuantity(quantity)) return Status::BadField;
  const Status s = checkNodeFrame(frame, sensorFunctionCode(quantity), node);
  if (s != Status::Ok) return s;
  const uint8_t counter = static_cast<uint8_t>(frame.data[6] >> 4);
  const uint8_t status = frame.data[6] & 0x0Fu;
  if (counter >= kCounterModulus || (status & 0x08u) != 0) return Status::BadField;
  int16_t raw[3];
  for (int i = 0; i < 3; ++i) {
    raw[i] = getI16(frame.data + 2 * i);
    if (raw[i] == kInt16Reserved) return Status::BadField;
  }
  const double lsb = sensorLsb(quantity);
  for (int i = 0; i < 3; ++i) sample.value[i] = raw[i] * lsb;
  sample.counter = counter;
  sample.status = status;
  return Status::Ok;
}

namespace {
// 1/sqrt(2) = 23170.48 LSB; one LSB of slack for rounding at the boundary.
constexpr int kOrientationMaxRaw = 23171;
}  // namespace

Status encodeOrientation(uint8_t node, const double wxyz[4], uint8_t counter, uint8_t status,
                         CanFrame& frame) {
  Status s = startFrame(kFnSensorA, node, frame);
  if (s != Status::Ok) return s;
  if (counter >= kCounterModulus || (status & 0xFCu) != 0) return failEncode(Status::BadField, frame);
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(wxyz[i])) return failEncode(Status::NotFinite, frame);
  }
  const double norm = std::sqrt(wxyz[0] * wxyz[0] + wxyz[1] * wxyz[1] + wxyz[2] * wxyz[2] +
                                wxyz[3] * wxyz[3]);
  if (std::fabs(norm - 1.0) > 1e-3) return failEncode(Status::OutOfRange, frame);
  int largest = 0;
  for (int i = 1; i < 4; ++i) {
    if (std::fabs(wxyz[i]) > std::fabs(wxyz[largest])) largest = i;
  }
  // q and -q are the same rotation: make the left-out component positive so that the
  // receiver can recover it; normalise so that the sent components are consistent.
  const double scale = (wxyz[largest] < 0.0 ? -1.0 : 1.0) / norm;
  int k = 0;
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    int16_t raw = 0;
    quantI16(scale * wxyz[i], kOrientationLsb, raw);  // |value| <= 1/sqrt 2: never clips
    putI16(frame.data + 2 * k, raw);
    ++k;
  }
  frame.data[6] = static_cast<uint8_t>((counter << 4) | (largest << 2) | status);
  sealFrame(frame);
  return Status::Ok;
}

Status decodeOrientation(const CanFrame& frame, uint8_t node, double wxyz[4], uint8_t& counter,
                         uint8_t& status) {
  const Status s = checkNodeFrame(frame, kFnSensorA, node);
  if (s != Status::Ok) return s;
  const uint8_t c = static_cast<uint8_t>(frame.data[6] >> 4);
  if (c >= kCounterModulus) return Status::BadField;
  const int largest = (frame.data[6] >> 2) & 0x03;
  double sent[3];
  double sum2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const int16_t raw = getI16(frame.data + 2 * k);
    if (raw > kOrientationMaxRaw || raw < -kOrientationMaxRaw) return Status::BadField;
    sent[k] = raw * kOrientationLsb;
    sum2 += sent[k] * sent[k];
  }
  if (sum2 > 1.0) return Status::BadField;
  int k = 0;
  for (int i = 0; i < 4; ++i) {
    wxyz[i] = (i == largest) ? std::sqrt(1.0 - sum2) : sent[k++];
  }
  counter = c;
  status = frame.data[6] & 0x03u;
  return Status::Ok;
}

}  // namespace softwalk::hal::can
