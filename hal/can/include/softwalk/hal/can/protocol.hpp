// Codec of the softwalk servo protocol on classic CAN 2.0A (1 Mbit/s, 8-byte frames).
//
// hal/can/PROTOCOL.md is the source of truth: every constant, scale and byte position
// below is specified there, with worked examples that the tests check byte for byte.
//
// Every function here is allocation-free, never throws and does no I/O, so both the
// host's real-time tick and the servo emulator can call it. Results are Status values.
// Encoders write the frame only when they return Ok or Saturated (see frameWritten());
// on any other status the output frame is left with dlc = 0 so it cannot be sent by
// mistake. Decoders fill their output only when they return Ok.
#pragma once

#include <cstddef>
#include <cstdint>

namespace softwalk::hal::can {

/// One classic CAN frame: 11-bit identifier, data length code 0..8, payload.
struct CanFrame {
  uint32_t id = 0;
  uint8_t dlc = 0;
  uint8_t data[8] = {0, 0, 0, 0, 0, 0, 0, 0};
};

enum class Status : uint8_t {
  Ok = 0,
  Saturated,   ///< encoded, but at least one field was clipped to its range
  NotFinite,   ///< NaN or +-inf input: nothing encoded
  OutOfRange,  ///< input outside a field that must not be clipped (position, config)
  BadCrc,      ///< CRC-8 over (CAN ID, payload) does not match
  BadLength,   ///< DLC is not the one the frame type requires
  BadId,       ///< not the expected function code / node, or node outside 1..127
  BadField,    ///< reserved bit set, reserved value used, unknown enum value
  CounterGap,  ///< counter advanced by more than one: frames were lost (data is fresh)
  Duplicate,   ///< counter did not advance: repeated or stale frame
};

const char* toString(Status status);

/// True when an encoder produced a frame that may be sent.
constexpr bool frameWritten(Status s) { return s == Status::Ok || s == Status::Saturated; }

// ---- identifiers (function code + node), PROTOCOL.md section 2 -------------------------
constexpr uint32_t kIdEStop = 0x000;
constexpr uint32_t kIdSync = 0x080;
constexpr uint32_t kFnCommand = 0x100;
constexpr uint32_t kFnFeedback = 0x180;
constexpr uint32_t kFnSensorA = 0x200;
constexpr uint32_t kFnSlowFeedback = 0x280;
constexpr uint32_t kFnSensorB = 0x300;
constexpr uint32_t kFnSensorC = 0x380;
constexpr uint32_t kFnConfigResponse = 0x580;
constexpr uint32_t kFnConfigRequest = 0x600;
constexpr uint32_t kFnHeartbeat = 0x700;
constexpr uint8_t kMinNode = 1;
constexpr uint8_t kMaxNode = 127;

constexpr uint8_t kProtocolVersion = 1;

enum class FrameKind : uint8_t {
  EStop, Sync, Command, Feedback, SensorA, SlowFeedback, SensorB, SensorC,
  ConfigResponse, ConfigRequest, Heartbeat, Unknown,
};

/// Splits an identifier into its frame kind and node (node = 0 for e-stop and SYNC).
FrameKind classify(uint32_t id, uint8_t& node);

constexpr bool validNode(uint8_t node) { return node >= kMinNode && node <= kMaxNode; }

// ---- integrity: CRC-8/SAE-J1850 with the CAN ID as implicit data ID --------------------
/// CRC-8/SAE-J1850: poly 0x1D, init 0xFF, no reflection, xorout 0xFF; check("123456789")
/// = 0x4B.
uint8_t crc8SaeJ1850(const uint8_t* bytes, size_t count);

/// The frame CRC: CRC-8/SAE-J1850 over (id & 0xFF, (id >> 8) & 0x07, payload[0..n-1]).
uint8_t frameCrc(uint32_t id, const uint8_t* payload, size_t count);

// ---- rolling counter: 4 bits, 0..14, 15 reserved ("none") ------------------------------
constexpr uint8_t kCounterModulus = 15;
constexpr uint8_t kCounterNone = 15;

constexpr uint8_t nextCounter(uint8_t c) {
  return static_cast<uint8_t>((c + 1u) % kCounterModulus);
}

/// How far `to` is ahead of `from`, modulo 15 (0 = same counter). Both must be 0..14.
constexpr uint8_t counterDistance(uint8_t from, uint8_t to) {
  return static_cast<uint8_t>((to + kCounterModulus - from) % kCounterModulus);
}

/// Freshness of one counter stream (one joint's feedback, one servo's commands).
/// accept(): Ok if the counter advanced by one (or on the first frame after reset()),
/// CounterGap if it advanced by 2..14 (frames were lost; the frame itself is fresh),
/// Duplicate if it did not advance, BadField for 15. A Duplicate leaves the state as is.
class CounterTracker {
 public:
  Status accept(uint8_t counter);
  void reset() { synced_ = false; }
  bool synced() const { return synced_; }
  uint8_t last() const { return last_; }
  uint32_t acceptedCount() const { return accepted_; }
  uint32_t gapCount() const { return gaps_; }
  uint32_t lostCount() const { return lost_; }
  uint32_t duplicateCount() const { return duplicates_; }

 private:
  bool synced_ = false;
  uint8_t last_ = 0;
  uint32_t accepted_ = 0;
  uint32_t gaps_ = 0;
  uint32_t lost_ = 0;
  uint32_t duplicates_ = 0;
};

// ---- scales (PROTOCOL.md section 3) ----------------------------------------------------
constexpr double kPositionLsbRad = 1e-6;        ///< int32, INT32_MIN reserved
constexpr double kTorqueLsbNm = 0.01;           ///< int16, INT16_MIN reserved
constexpr double kVelocityLsbRadPerS = 0.0005;  ///< int16, INT16_MIN reserved
constexpr double kSupplyLsbV = 0.25;            ///< uint8
constexpr int32_t kPositionReserved = INT32_MIN;
constexpr int16_t kInt16Reserved = INT16_MIN;
constexpr int8_t kTemperatureUnavailable = INT8_MIN;

// ---- servo modes and states ------------------------------------------------------------
/// Mode requested in a cyclic command (3 bits).
enum class CommandMode : uint8_t {
  DampedHold = 0,         ///< low stiffness + damping about the latched position
  Position = 1,           ///< track q_des with the configured kp/kd, plus tau_ff
  ZeroTorqueDamping = 2,  ///< no stiffness, damping only
  Off = 3,                ///< power stage off (latched: leaving it needs a clear)
};

/// State reported by a servo (4 bits).
enum class ServoState : uint8_t {
  Off = 0,                ///< power stage off (boot state, or commanded Off)
  Ready = 1,              ///< cleared, damped hold, waiting for the first valid command
  Position = 2,
  DampedHold = 3,
  ZeroTorqueDamping = 4,
  TimeoutHold = 5,        ///< latched damped hold after a watchdog timeout
  EStopHold = 6,          ///< latched safe state after a broadcast e-stop
  Fault = 7,              ///< latched servo fault (see fault bits / heartbeat code)
};

const char* toString(ServoState state);

/// Fault bits of the slow feedback (latched summary, cleared by a config Clear).
namespace fault_bit {
constexpr uint8_t kOverTemperature = 1u << 0;
constexpr uint8_t kDriver = 1u << 1;         ///< over-current, gate driver, phase fault
constexpr uint8_t kEncoder = 1u << 2;
constexpr uint8_t kPositionLimit = 1u << 3;
constexpr uint8_t kTrackingError = 1u << 4;
constexpr uint8_t kSupplyVoltage = 1u << 5;  ///< under- or over-voltage
constexpr uint8_t kWatchdog = 1u << 6;
constexpr uint8_t kEStop = 1u << 7;
}  // namespace fault_bit

/// Heartbeat fault codes (uint16). 0x0100 and up: informational "limiting" codes.
namespace fault_code {
constexpr uint16_t kNone = 0;
constexpr uint16_t kWatchdogTimeout = 1;
constexpr uint16_t kEStop = 2;
constexpr uint16_t kMotorOverTemperature = 3;
constexpr uint16_t kDriverOverTemperature = 4;
constexpr uint16_t kOverCurrent = 5;
constexpr uint16_t kEncoder = 6;
constexpr uint16_t kPositionLimit = 7;
constexpr uint16_t kTrackingError = 8;
constexpr uint16_t kUnderVoltage = 9;
constexpr uint16_t kOverVoltage = 10;
constexpr uint16_t kConfigInvalid = 11;
constexpr uint16_t kLimitingTorque = 0x0101;
constexpr uint16_t kLimitingVelocity = 0x0102;
constexpr uint16_t kLimitingTemperature = 0x0103;
constexpr uint16_t kLimitingPosition = 0x0104;
}  // namespace fault_code

// ---- cyclic command 0x100 + node (host -> servo) ---------------------------------------
struct CyclicCommand {
  CommandMode mode = CommandMode::DampedHold;
  /// Position mode only: hold the position measured when this command is applied
  /// (q_des = INT32_MIN on the wire). position_rad is then ignored.
  bool hold_current_position = false;
  double position_rad = 0.0;  ///< Position mode: |q| <= 2147.483647 rad, never clipped
  double torque_ff_Nm = 0.0;  ///< Position mode: clipped to +-327.67 Nm
  uint8_t counter = 0;        ///< 0..14
};

/// Non-Position modes carry q_des = INT32_MIN and tau_ff = 0 (their position and torque
/// inputs are ignored), so no payload means two things.
Status encodeCommand(uint8_t node, const CyclicCommand& command, CanFrame& frame);
Status decodeCommand(const CanFrame& frame, uint8_t node, CyclicCommand& command);

// ---- cyclic feedback 0x180 + node (servo -> host) --------------------------------------
struct CyclicFeedback {
  bool position_valid = true;   ///< false: q = INT32_MIN on the wire (encoder lost)
  double position_rad = 0.0;
  bool velocity_valid = true;   ///< false: dq = INT16_MIN on the wire
  double velocity_rad_s = 0.0;  ///< clipped to +-16.3835 rad/s
  uint8_t command_echo = kCounterNone;  ///< counter of the last applied command, 15 = none
  ServoState state = ServoState::Off;
};

Status encodeFeedback(uint8_t node, const CyclicFeedback& feedback, CanFrame& frame);
Status decodeFeedback(const CanFrame& frame, uint8_t node, CyclicFeedback& feedback);

// ---- slow feedback 0x280 + node (servo -> host) ----------------------------------------
struct SlowFeedback {
  bool torque_valid = true;
  double torque_Nm = 0.0;              ///< measured joint torque, clipped to +-327.67 Nm
  int motor_temperature_C = kTemperatureUnavailable;   ///< -127..127, -128 = unavailable
  int driver_temperature_C = kTemperatureUnavailable;
  uint8_t fault_bits = 0;
  double supply_voltage_V = 0.0;       ///< 0..63.75 V, clipped
  uint8_t counter = 0;                 ///< own rolling counter 0..14
  ServoState state = ServoState::Off;
};

Status encodeSlowFeedback(uint8_t node, const SlowFeedback& slow, CanFrame& frame);
Status decodeSlowFeedback(const CanFrame& frame, uint8_t node, SlowFeedback& slow);

// ---- heartbeat 0x700 + node (servo or sensor -> host) ----------------------------------
struct Heartbeat {
  ServoState state = ServoState::Off;  ///< sensors report Position when streaming
  uint16_t fault_code = fault_code::kNone;
  uint8_t protocol_version = kProtocolVersion;
  uint32_t uptime_10ms = 0;  ///< 24 bits on the wire, wraps after 46.6 h
};

Status encodeHeartbeat(uint8_t node, const Heartbeat& heartbeat, CanFrame& frame);
Status decodeHeartbeat(const CanFrame& frame, uint8_t node, Heartbeat& heartbeat);

// ---- broadcast e-stop 0x000 and SYNC 0x080 (host -> all) -------------------------------
enum class EStopAction : uint8_t { DampedHold = 1, ZeroTorqueDamping = 2, Off = 3 };

struct EStop {
  EStopAction action = EStopAction::DampedHold;
  uint8_t reason = 0;   ///< host's reason code, logged by the servos
  uint8_t counter = 0;  ///< 0..14
};

Status encodeEStop(const EStop& estop, CanFrame& frame);
/// A servo acts on any frame with ID 0x000 (PROTOCOL.md 4.7): when this returns an error
/// it still enters EStopHold with the damped-hold action.
Status decodeEStop(const CanFrame& frame, EStop& estop);

Status encodeSync(uint8_t tick, CanFrame& frame);
Status decodeSync(const CanFrame& frame, uint8_t& tick);

// ---- configuration 0x600 + node request, 0x580 + node response -------------------------
enum class ConfigOp : uint8_t { Write = 1, Read = 2, Clear = 3 };
enum class ConfigResult : uint8_t { Ok = 0, Clamped = 1, Rejected = 2, Refused = 3 };

enum class ConfigParam : uint8_t {
  None = 0,                 ///< Clear carries no parameter
  Kp = 1,                   ///< [Nm/rad], LSB 0.01
  Kd = 2,                   ///< [Nm s/rad], LSB 0.001
  PositionMin = 3,          ///< [rad], LSB 1e-6
  PositionMax = 4,          ///< [rad], LSB 1e-6
  VelocityLimit = 5,        ///< [rad/s], LSB 1e-6
  TorqueLimit = 6,          ///< [Nm], LSB 0.01
  WatchdogTimeout = 7,      ///< [s], LSB 1e-6
  HoldKd = 8,               ///< damped-hold damping [Nm s/rad], LSB 0.001
  SlowFeedbackDivider = 9,  ///< [SYNC ticks], LSB 1
  HeartbeatPeriod = 10,     ///< [s], LSB 1e-3
  TrackingErrorLimit = 11,  ///< [rad], LSB 1e-6
};

/// LSB and accepted SI range of a parameter; false for None and unknown values.
bool configParamInfo(ConfigParam param, double& lsb, double& min_si, double& max_si);

struct ConfigRequest {
  ConfigOp op = ConfigOp::Read;
  ConfigParam param = ConfigParam::None;
  uint8_t transaction = 0;  ///< echoed in the response
  int32_t value_raw = 0;    ///< in the parameter's LSB; 0 for Read and Clear
};

struct ConfigResponse {
  ConfigOp op = ConfigOp::Read;
  ConfigResult result = ConfigResult::Ok;
  ConfigParam param = ConfigParam::None;
  uint8_t transaction = 0;
  int32_t value_raw = 0;  ///< the value now in effect (after a clamp), or the value read
};

/// Write request from an SI value: rounded to the LSB; NotFinite / OutOfRange outside the
/// parameter's range (configuration values are never clipped silently).
Status makeConfigWrite(ConfigParam param, double value_si, uint8_t transaction,
                       ConfigRequest& request);

Status encodeConfigRequest(uint8_t node, const ConfigRequest& request, CanFrame& frame);
Status decodeConfigRequest(const CanFrame& frame, uint8_t node, ConfigRequest& request);
Status encodeConfigResponse(uint8_t node, const ConfigResponse& response, CanFrame& frame);
Status decodeConfigResponse(const CanFrame& frame, uint8_t node, ConfigResponse& response);

// ---- F/T and IMU frames (sensor nodes) -------------------------------------------------
/// Which quantity a three-channel int16 sensor frame carries; fixes function code and LSB.
enum class SensorQuantity : uint8_t {
  Force,               ///< F/T node, 0x200 + node, LSB 0.1 N
  Torque,              ///< F/T node, 0x300 + node, LSB 0.01 Nm
  Orientation,         ///< IMU node, 0x200 + node, quaternion "smallest three", LSB 2^-15
  AngularVelocity,     ///< IMU node, 0x300 + node, LSB 0.001 rad/s
  LinearAcceleration,  ///< IMU node, 0x380 + node, LSB 0.002 m/s^2
};

uint32_t sensorFunctionCode(SensorQuantity quantity);
double sensorLsb(SensorQuantity quantity);

/// Sensor status bits (low nibble of byte 6). The orientation frame keeps bits 0 and 1
/// and uses bits 3..2 for the index of the component it leaves out.
namespace sensor_status {
constexpr uint8_t kFault = 1u << 0;      ///< data not usable
constexpr uint8_t kNotReady = 1u << 1;   ///< initialising or calibrating
constexpr uint8_t kOverrange = 1u << 2;  ///< a channel is clipped (set by the encoder too)
}  // namespace sensor_status

struct SensorTriple {
  double value[3] = {0.0, 0.0, 0.0};  ///< x, y, z in the sensor frame
  uint8_t counter = 0;                ///< sample counter; all frames of a sample share it
  uint8_t status = 0;                 ///< sensor_status bits
};

/// Force, Torque, AngularVelocity, LinearAcceleration (Orientation: BadField, see below).
Status encodeSensor(uint8_t node, SensorQuantity quantity, const SensorTriple& sample,
                    CanFrame& frame);
Status decodeSensor(const CanFrame& frame, uint8_t node, SensorQuantity quantity,
                    SensorTriple& sample);

/// Orientation frame from a unit quaternion (w, x, y, z), "smallest three": the component
/// of largest magnitude is left out (its index in 2 bits), the sign is chosen so that it
/// is positive, and the other three (each within +-1/sqrt 2) are sent. NotFinite for
/// non-finite input, OutOfRange when the norm is not within 1e-3 of 1. `status` may carry
/// kFault and kNotReady only.
Status encodeOrientation(uint8_t node, const double wxyz[4], uint8_t counter,
                         uint8_t status, CanFrame& frame);
/// Recovers the left-out component as sqrt(1 - sum of squares); BadField when a sent
/// component exceeds 1/sqrt 2 or the squares sum above 1.
Status decodeOrientation(const CanFrame& frame, uint8_t node, double wxyz[4],
                         uint8_t& counter, uint8_t& status);

// ---- bus budget (PROTOCOL.md section 6) ------------------------------------------------
/// Bits on the wire of a classic base-format frame with `dlc` data bytes, worst-case bit
/// stuffing and the 3-bit interframe space: 47 + 8 dlc + floor((34 + 8 dlc - 1) / 4).
constexpr int worstCaseFrameBits(int dlc) { return 47 + 8 * dlc + (34 + 8 * dlc - 1) / 4; }

}  // namespace softwalk::hal::can
