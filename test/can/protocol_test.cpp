// Servo protocol codec against hal/can/PROTOCOL.md: the worked examples byte for byte,
// round trips, saturation, non-finite inputs, integrity checks and counters.
#include "softwalk/hal/can/protocol.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace softwalk::hal::can {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// CRC-8/SAE-J1850 written as plain polynomial division over the message bits, MSB first
// (augmented form), independent of the codec's byte-wise loop.
uint8_t referenceCrc(const std::vector<uint8_t>& message) {
  std::vector<uint8_t> bytes = message;
  bytes[0] ^= 0xFF;  // init 0xFF is equivalent to inverting the first 8 message bits
  uint16_t reg = 0;
  for (size_t i = 0; i < bytes.size() + 1; ++i) {
    const uint8_t byte = i < bytes.size() ? bytes[i] : 0;
    for (int b = 7; b >= 0; --b) {
      reg = static_cast<uint16_t>((reg << 1) | ((byte >> b) & 1));
      if (reg & 0x100) reg ^= 0x11D;
    }
  }
  return static_cast<uint8_t>(reg ^ 0xFF);
}

uint8_t referenceFrameCrc(uint32_t id, const uint8_t* payload, size_t n) {
  std::vector<uint8_t> m = {static_cast<uint8_t>(id & 0xFF), static_cast<uint8_t>((id >> 8) & 7)};
  m.insert(m.end(), payload, payload + n);
  return referenceCrc(m);
}

CanFrame frameOf(uint32_t id, std::vector<uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<uint8_t>(bytes.size());
  for (size_t i = 0; i < bytes.size(); ++i) f.data[i] = bytes[i];
  return f;
}

// Rewrites byte 7 with a correct CRC so that a test can reach the field checks.
CanFrame resealed(CanFrame f) {
  f.data[7] = referenceFrameCrc(f.id, f.data, 7);
  return f;
}

void expectBytes(const CanFrame& f, uint32_t id, const std::vector<uint8_t>& bytes) {
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.dlc, bytes.size());
  for (size_t i = 0; i < bytes.size(); ++i) {
    EXPECT_EQ(f.data[i], bytes[i]) << "byte " << i;
  }
}

// ---- CRC -------------------------------------------------------------------------------
TEST(CanCrc, CatalogueCheckValue) {
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8SaeJ1850(check, sizeof(check)), 0x4B);  // reveng catalogue, CRC-8/SAE-J1850
}

TEST(CanCrc, MatchesPolynomialDivisionOnRandomMessages) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 500; ++trial) {
    const uint32_t id = rng() & 0x7FF;
    uint8_t payload[7];
    for (auto& b : payload) b = static_cast<uint8_t>(rng());
    EXPECT_EQ(frameCrc(id, payload, 7), referenceFrameCrc(id, payload, 7));
  }
}

// ---- worked examples (PROTOCOL.md section 5) -------------------------------------------
TEST(CanGolden, CommandPosition) {
  CyclicCommand c;
  c.mode = CommandMode::Position;
  c.position_rad = -0.387463;
  c.torque_ff_Nm = 12.34;
  c.counter = 5;
  CanFrame f;
  ASSERT_EQ(encodeCommand(3, c, f), Status::Ok);
  expectBytes(f, 0x103, {0x79, 0x16, 0xFA, 0xFF, 0xD2, 0x04, 0x52, 0x72});
  EXPECT_EQ(f.data[7], referenceFrameCrc(0x103, f.data, 7));
  CyclicCommand d;
  ASSERT_EQ(decodeCommand(f, 3, d), Status::Ok);
  EXPECT_EQ(d.mode, CommandMode::Position);
  EXPECT_FALSE(d.hold_current_position);
  EXPECT_NEAR(d.position_rad, -0.387463, 1e-12);
  EXPECT_NEAR(d.torque_ff_Nm, 12.34, 1e-12);
  EXPECT_EQ(d.counter, 5);
}

TEST(CanGolden, CommandHoldCurrentPosition) {
  CyclicCommand c;
  c.mode = CommandMode::Position;
  c.hold_current_position = true;
  c.position_rad = 1.0;  // ignored
  c.counter = 6;
  CanFrame f;
  ASSERT_EQ(encodeCommand(3, c, f), Status::Ok);
  expectBytes(f, 0x103, {0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x62, 0x17});
  CyclicCommand d;
  ASSERT_EQ(decodeCommand(f, 3, d), Status::Ok);
  EXPECT_TRUE(d.hold_current_position);
  EXPECT_EQ(d.mode, CommandMode::Position);
}

TEST(CanGolden, CommandDampedHold) {
  CyclicCommand c;
  c.mode = CommandMode::DampedHold;
  c.counter = 7;
  CanFrame f;
  ASSERT_EQ(encodeCommand(3, c, f), Status::Ok);
  expectBytes(f, 0x103, {0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x70, 0xE0});
  CyclicCommand d;
  ASSERT_EQ(decodeCommand(f, 3, d), Status::Ok);
  EXPECT_EQ(d.mode, CommandMode::DampedHold);
  EXPECT_EQ(d.counter, 7);
}

TEST(CanGolden, Feedback) {
  CyclicFeedback fb;
  fb.position_rad = -0.387001;
  fb.velocity_rad_s = 0.25;
  fb.command_echo = 5;
  fb.state = ServoState::Position;
  CanFrame f;
  ASSERT_EQ(encodeFeedback(3, fb, f), Status::Ok);
  expectBytes(f, 0x183, {0x47, 0x18, 0xFA, 0xFF, 0xF4, 0x01, 0x52, 0x82});
  CyclicFeedback d;
  ASSERT_EQ(decodeFeedback(f, 3, d), Status::Ok);
  EXPECT_NEAR(d.position_rad, -0.387001, 1e-12);
  EXPECT_NEAR(d.velocity_rad_s, 0.25, 1e-12);
  EXPECT_EQ(d.command_echo, 5);
  EXPECT_EQ(d.state, ServoState::Position);
}

TEST(CanGolden, SlowFeedback) {
  SlowFeedback s;
  s.torque_Nm = -45.67;
  s.motor_temperature_C = 41;
  s.driver_temperature_C = 38;
  s.supply_voltage_V = 48.0;
  s.counter = 9;
  s.state = ServoState::Position;
  CanFrame f;
  ASSERT_EQ(encodeSlowFeedback(3, s, f), Status::Ok);
  expectBytes(f, 0x283, {0x29, 0xEE, 0x29, 0x26, 0x00, 0xC0, 0x92, 0x2B});

  s.torque_Nm = 0.0;
  s.fault_bits = fault_bit::kWatchdog;
  s.state = ServoState::TimeoutHold;
  s.counter = 10;
  ASSERT_EQ(encodeSlowFeedback(3, s, f), Status::Ok);
  expectBytes(f, 0x283, {0x00, 0x00, 0x29, 0x26, 0x40, 0xC0, 0xA5, 0xE9});
  SlowFeedback d;
  ASSERT_EQ(decodeSlowFeedback(f, 3, d), Status::Ok);
  EXPECT_EQ(d.fault_bits, fault_bit::kWatchdog);
  EXPECT_EQ(d.state, ServoState::TimeoutHold);
  EXPECT_EQ(d.motor_temperature_C, 41);
  EXPECT_EQ(d.driver_temperature_C, 38);
  EXPECT_DOUBLE_EQ(d.supply_voltage_V, 48.0);
}

TEST(CanGolden, Heartbeat) {
  Heartbeat h;
  h.state = ServoState::Position;
  h.fault_code = fault_code::kLimitingTorque;
  h.uptime_10ms = 123456;
  CanFrame f;
  ASSERT_EQ(encodeHeartbeat(3, h, f), Status::Ok);
  expectBytes(f, 0x703, {0x02, 0x01, 0x01, 0x01, 0x40, 0xE2, 0x01, 0xEB});
  Heartbeat d;
  ASSERT_EQ(decodeHeartbeat(f, 3, d), Status::Ok);
  EXPECT_EQ(d.uptime_10ms, 123456u);
  EXPECT_EQ(d.fault_code, 0x0101);
  EXPECT_EQ(d.protocol_version, kProtocolVersion);
}

TEST(CanGolden, EStopAndSync) {
  EStop e;
  e.action = EStopAction::DampedHold;
  e.reason = 0x21;
  CanFrame f;
  ASSERT_EQ(encodeEStop(e, f), Status::Ok);
  expectBytes(f, 0x000, {0x01, 0x21, 0x00, 0x00, 0x00, 0x00, 0x00, 0x4F});
  EStop d;
  ASSERT_EQ(decodeEStop(f, d), Status::Ok);
  EXPECT_EQ(d.reason, 0x21);

  ASSERT_EQ(encodeSync(0x2A, f), Status::Ok);
  expectBytes(f, 0x080, {0x2A, 0x64});
  uint8_t tick = 0;
  ASSERT_EQ(decodeSync(f, tick), Status::Ok);
  EXPECT_EQ(tick, 0x2A);
}

TEST(CanGolden, ConfigWriteAndAck) {
  ConfigRequest r;
  ASSERT_EQ(makeConfigWrite(ConfigParam::WatchdogTimeout, 0.015, 0x11, r), Status::Ok);
  CanFrame f;
  ASSERT_EQ(encodeConfigRequest(3, r, f), Status::Ok);
  expectBytes(f, 0x603, {0x01, 0x07, 0x11, 0x98, 0x3A, 0x00, 0x00, 0xB1});
  ConfigResponse a;
  a.op = ConfigOp::Write;
  a.param = ConfigParam::WatchdogTimeout;
  a.transaction = 0x11;
  a.value_raw = 15000;
  ASSERT_EQ(encodeConfigResponse(3, a, f), Status::Ok);
  expectBytes(f, 0x583, {0x01, 0x07, 0x11, 0x98, 0x3A, 0x00, 0x00, 0xA0});

  ASSERT_EQ(makeConfigWrite(ConfigParam::TorqueLimit, 300.0, 0x12, r), Status::Ok);
  ASSERT_EQ(encodeConfigRequest(3, r, f), Status::Ok);
  expectBytes(f, 0x603, {0x01, 0x06, 0x12, 0x30, 0x75, 0x00, 0x00, 0x4C});
  a.result = ConfigResult::Clamped;
  a.param = ConfigParam::TorqueLimit;
  a.transaction = 0x12;
  a.value_raw = 11500;
  ASSERT_EQ(encodeConfigResponse(3, a, f), Status::Ok);
  expectBytes(f, 0x583, {0x41, 0x06, 0x12, 0xEC, 0x2C, 0x00, 0x00, 0x2E});
  ConfigResponse d;
  ASSERT_EQ(decodeConfigResponse(f, 3, d), Status::Ok);
  EXPECT_EQ(d.result, ConfigResult::Clamped);
  EXPECT_EQ(d.value_raw, 11500);
}

TEST(CanGolden, ConfigClear) {
  ConfigRequest r;
  r.op = ConfigOp::Clear;
  r.transaction = 0x13;
  CanFrame f;
  ASSERT_EQ(encodeConfigRequest(3, r, f), Status::Ok);
  expectBytes(f, 0x603, {0x03, 0x00, 0x13, 0x00, 0x00, 0x00, 0x00, 0xBB});
  ConfigResponse a;
  a.op = ConfigOp::Clear;
  a.transaction = 0x13;
  ASSERT_EQ(encodeConfigResponse(3, a, f), Status::Ok);
  expectBytes(f, 0x583, {0x03, 0x00, 0x13, 0x00, 0x00, 0x00, 0x00, 0xAA});
}

TEST(CanGolden, ForceTorque) {
  SensorTriple s;
  s.value[0] = 12.3;
  s.value[1] = -4.5;
  s.value[2] = 187.6;
  s.counter = 3;
  CanFrame f;
  ASSERT_EQ(encodeSensor(32, SensorQuantity::Force, s, f), Status::Ok);
  expectBytes(f, 0x220, {0x7B, 0x00, 0xD3, 0xFF, 0x54, 0x07, 0x30, 0x44});
  s.value[0] = 1.23;
  s.value[1] = -0.45;
  s.value[2] = 3.21;
  ASSERT_EQ(encodeSensor(32, SensorQuantity::Torque, s, f), Status::Ok);
  expectBytes(f, 0x320, {0x7B, 0x00, 0xD3, 0xFF, 0x41, 0x01, 0x30, 0x3F});
  SensorTriple d;
  ASSERT_EQ(decodeSensor(f, 32, SensorQuantity::Torque, d), Status::Ok);
  EXPECT_NEAR(d.value[2], 3.21, 1e-12);
  // The same frame read as the force channel is addressed differently: rejected.
  EXPECT_EQ(decodeSensor(f, 32, SensorQuantity::Force, d), Status::BadId);
}

TEST(CanGolden, Imu) {
  const double half = 0.5 * 170.0 * M_PI / 180.0;  // pelvis yawed by 170 deg
  const double q[4] = {std::cos(half), 0.0, 0.0, std::sin(half)};
  CanFrame f;
  ASSERT_EQ(encodeOrientation(48, q, 7, 0, f), Status::Ok);
  expectBytes(f, 0x230, {0x28, 0x0B, 0x00, 0x00, 0x00, 0x00, 0x7C, 0x58});
  double d[4];
  uint8_t counter = 0;
  uint8_t status = 0;
  ASSERT_EQ(decodeOrientation(f, 48, d, counter, status), Status::Ok);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(d[i], q[i], 2e-5);
  EXPECT_EQ(counter, 7);

  SensorTriple g;
  g.value[0] = 0.012;
  g.value[1] = -0.034;
  g.value[2] = 0.5;
  g.counter = 7;
  ASSERT_EQ(encodeSensor(48, SensorQuantity::AngularVelocity, g, f), Status::Ok);
  expectBytes(f, 0x330, {0x0C, 0x00, 0xDE, 0xFF, 0xF4, 0x01, 0x70, 0x7D});
  g.value[0] = 0.12;
  g.value[1] = -0.05;
  g.value[2] = 9.81;
  ASSERT_EQ(encodeSensor(48, SensorQuantity::LinearAcceleration, g, f), Status::Ok);
  expectBytes(f, 0x3B0, {0x3C, 0x00, 0xE7, 0xFF, 0x29, 0x13, 0x70, 0x78});
}

// ---- round trips -----------------------------------------------------------------------
TEST(CanRoundTrip, RandomCommandsFeedbackAndSlowFeedback) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> pos(-3.2, 3.2);
  std::uniform_real_distribution<double> tau(-327.0, 327.0);
  std::uniform_real_distribution<double> vel(-16.0, 16.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const uint8_t node = static_cast<uint8_t>(1 + rng() % 127);
    CyclicCommand c;
    c.mode = CommandMode::Position;
    c.position_rad = pos(rng);
    c.torque_ff_Nm = tau(rng);
    c.counter = static_cast<uint8_t>(rng() % 15);
    CanFrame f;
    ASSERT_EQ(encodeCommand(node, c, f), Status::Ok);
    CyclicCommand cd;
    ASSERT_EQ(decodeCommand(f, node, cd), Status::Ok);
    EXPECT_LE(std::fabs(cd.position_rad - c.position_rad), 0.5e-6 + 1e-12);
    EXPECT_LE(std::fabs(cd.torque_ff_Nm - c.torque_ff_Nm), 0.005 + 1e-12);
    EXPECT_EQ(cd.counter, c.counter);

    CyclicFeedback fb;
    fb.position_rad = pos(rng);
    fb.velocity_rad_s = vel(rng);
    fb.command_echo = static_cast<uint8_t>(rng() % 16);
    fb.state = static_cast<ServoState>(rng() % 8);
    ASSERT_EQ(encodeFeedback(node, fb, f), Status::Ok);
    CyclicFeedback fd;
    ASSERT_EQ(decodeFeedback(f, node, fd), Status::Ok);
    EXPECT_LE(std::fabs(fd.position_rad - fb.position_rad), 0.5e-6 + 1e-12);
    EXPECT_LE(std::fabs(fd.velocity_rad_s - fb.velocity_rad_s), 0.25e-3 + 1e-12);
    EXPECT_EQ(fd.command_echo, fb.command_echo);
    EXPECT_EQ(fd.state, fb.state);

    SlowFeedback s;
    s.torque_Nm = tau(rng);
    s.motor_temperature_C = static_cast<int>(rng() % 255) - 127;
    s.driver_temperature_C = static_cast<int>(rng() % 256) - 128;
    s.fault_bits = static_cast<uint8_t>(rng());
    s.supply_voltage_V = 0.25 * (rng() % 256);
    s.counter = static_cast<uint8_t>(rng() % 15);
    s.state = static_cast<ServoState>(rng() % 8);
    ASSERT_EQ(encodeSlowFeedback(node, s, f), Status::Ok);
    SlowFeedback sd;
    ASSERT_EQ(decodeSlowFeedback(f, node, sd), Status::Ok);
    EXPECT_LE(std::fabs(sd.torque_Nm - s.torque_Nm), 0.005 + 1e-12);
    EXPECT_EQ(sd.motor_temperature_C, s.motor_temperature_C);
    EXPECT_EQ(sd.driver_temperature_C, s.driver_temperature_C);
    EXPECT_EQ(sd.fault_bits, s.fault_bits);
    EXPECT_DOUBLE_EQ(sd.supply_voltage_V, s.supply_voltage_V);
    EXPECT_EQ(sd.counter, s.counter);
    EXPECT_EQ(sd.state, s.state);
  }
}

TEST(CanRoundTrip, RandomQuaternionsAnySign) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 5000; ++trial) {
    double q[4];
    double norm = 0.0;
    for (double& c : q) { c = n(rng); norm += c * c; }
    norm = std::sqrt(norm);
    for (double& c : q) c /= norm;
    CanFrame f;
    ASSERT_EQ(encodeOrientation(48, q, static_cast<uint8_t>(trial % 15), 0, f), Status::Ok);
    double d[4];
    uint8_t counter = 0;
    uint8_t status = 0;
    ASSERT_EQ(decodeOrientation(f, 48, d, counter, status), Status::Ok);
    // Same rotation: q and -q agree; |<q, d>| = 1 within quantisation.
    const double dot = q[0] * d[0] + q[1] * d[1] + q[2] * d[2] + q[3] * d[3];
    EXPECT_GT(std::fabs(dot), 1.0 - 1e-8);
    double dnorm = 0.0;
    for (double c : d) dnorm += c * c;
    EXPECT_NEAR(dnorm, 1.0, 1e-9);
  }
}

TEST(CanRoundTrip, RandomSensors) {
  std::mt19937 rng(11);
  const SensorQuantity kinds[] = {SensorQuantity::Force, SensorQuantity::Torque,
                                  SensorQuantity::AngularVelocity,
                                  SensorQuantity::LinearAcceleration};
  for (int trial = 0; trial < 1000; ++trial) {
    const SensorQuantity k = kinds[trial % 4];
    const double range = 32767.0 * sensorLsb(k);
    std::uniform_real_distribution<double> v(-range, range);
    SensorTriple s;
    for (double& x : s.value) x = v(rng);
    s.counter = static_cast<uint8_t>(rng() % 15);
    s.status = static_cast<uint8_t>(rng() % 4);
    CanFrame f;
    ASSERT_EQ(encodeSensor(20, k, s, f), Status::Ok);
    SensorTriple d;
    ASSERT_EQ(decodeSensor(f, 20, k, d), Status::Ok);
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::fabs(d.value[i] - s.value[i]), 0.5 * sensorLsb(k) + 1e-12);
    EXPECT_EQ(d.counter, s.counter);
    EXPECT_EQ(d.status, s.status);
  }
}

// ---- saturation and range edges --------------------------------------------------------
TEST(CanSaturation, TorqueClipsSymmetricallyAndNeverUsesTheReservedValue) {
  CyclicCommand c;
  c.mode = CommandMode::Position;
  c.position_rad = 0.1;
  CanFrame f;
  CyclicCommand d;
  c.torque_ff_Nm = 327.67;  // exactly the largest value
  ASSERT_EQ(encodeCommand(9, c, f), Status::Ok);
  ASSERT_EQ(decodeCommand(f, 9, d), Status::Ok);
  EXPECT_NEAR(d.torque_ff_Nm, 327.67, 1e-9);
  for (double tau : {327.676, 1e6, 1e300}) {
    c.torque_ff_Nm = tau;
    ASSERT_EQ(encodeCommand(9, c, f), Status::Saturated) << tau;
    EXPECT_EQ(f.data[4], 0xFF);
    EXPECT_EQ(f.data[5], 0x7F);
    ASSERT_EQ(decodeCommand(f, 9, d), Status::Ok);
    EXPECT_NEAR(d.torque_ff_Nm, 327.67, 1e-9);
    c.torque_ff_Nm = -tau;
    ASSERT_EQ(encodeCommand(9, c, f), Status::Saturated);
    EXPECT_EQ(f.data[4], 0x01);  // -32767, not the reserved -32768
    EXPECT_EQ(f.data[5], 0x80);
    ASSERT_EQ(decodeCommand(f, 9, d), Status::Ok);
    EXPECT_NEAR(d.torque_ff_Nm, -327.67, 1e-9);
  }
}

TEST(CanSaturation, PositionIsNeverClippedAndNeverAliasesHold) {
  CyclicCommand c;
  c.mode = CommandMode::Position;
  CanFrame f;
  c.position_rad = 2147.483647;
  EXPECT_EQ(encodeCommand(5, c, f), Status::Ok);
  c.position_rad = -2147.483647;
  EXPECT_EQ(encodeCommand(5, c, f), Status::Ok);
  CyclicCommand d;
  ASSERT_EQ(decodeCommand(f, 5, d), Status::Ok);
  EXPECT_FALSE(d.hold_current_position);
  // One LSB further would be INT32_MIN, the "hold current position" code: refused.
  for (double q : {-2147.483648, 2147.483648, 1e9, -1e9}) {
    c.position_rad = q;
    EXPECT_EQ(encodeCommand(5, c, f), Status::OutOfRange) << q;
    EXPECT_EQ(f.dlc, 0);
  }
}

TEST(CanSaturation, FeedbackSlowAndSensorFieldsClip) {
  CyclicFeedback fb;
  fb.position_rad = 0.3;
  fb.velocity_rad_s = 16.3835;
  CanFrame f;
  EXPECT_EQ(encodeFeedback(2, fb, f), Status::Ok);
  fb.velocity_rad_s = -40.0;
  ASSERT_EQ(encodeFeedback(2, fb, f), Status::Saturated);
  CyclicFeedback fd;
  ASSERT_EQ(decodeFeedback(f, 2, fd), Status::Ok);
  EXPECT_TRUE(fd.velocity_valid);
  EXPECT_NEAR(fd.velocity_rad_s, -16.3835, 1e-12);

  SlowFeedback s;
  s.motor_temperature_C = 300;
  s.driver_temperature_C = -200;
  s.supply_voltage_V = 80.0;
  ASSERT_EQ(encodeSlowFeedback(2, s, f), Status::Saturated);
  SlowFeedback sd;
  ASSERT_EQ(decodeSlowFeedback(f, 2, sd), Status::Ok);
  EXPECT_EQ(sd.motor_temperature_C, 127);
  EXPECT_EQ(sd.driver_temperature_C, -127);  // -128 stays "unavailable"
  EXPECT_DOUBLE_EQ(sd.supply_voltage_V, 63.75);

  SensorTriple t;
  t.value[2] = 5000.0;  // 5 kN exceeds the 3276.7 N range
  ASSERT_EQ(encodeSensor(32, SensorQuantity::Force, t, f), Status::Saturated);
  SensorTriple td;
  ASSERT_EQ(decodeSensor(f, 32, SensorQuantity::Force, td), Status::Ok);
  EXPECT_NEAR(td.value[2], 3276.7, 1e-9);
  EXPECT_TRUE(td.status & sensor_status::kOverrange);  // the receiver is told
}

TEST(CanSaturation, InvalidMarkersRoundTrip) {
  CyclicFeedback fb;
  fb.position_valid = false;
  fb.velocity_valid = false;
  fb.position_rad = kNaN;  // ignored when marked invalid
  fb.state = ServoState::Fault;
  CanFrame f;
  ASSERT_EQ(encodeFeedback(4, fb, f), Status::Ok);
  CyclicFeedback d;
  ASSERT_EQ(decodeFeedback(f, 4, d), Status::Ok);
  EXPECT_FALSE(d.position_valid);
  EXPECT_FALSE(d.velocity_valid);

  SlowFeedback s;
  s.torque_valid = false;
  ASSERT_EQ(encodeSlowFeedback(4, s, f), Status::Ok);
  SlowFeedback sd;
  ASSERT_EQ(decodeSlowFeedback(f, 4, sd), Status::Ok);
  EXPECT_FALSE(sd.torque_valid);
  EXPECT_EQ(sd.motor_temperature_C, kTemperatureUnavailable);
}

// ---- NaN and infinity ------------------------------------------------------------------
TEST(CanNonFinite, PositionCommandsAreNeverProduced) {
  for (double bad : {kNaN, kInf, -kInf}) {
    CyclicCommand c;
    c.mode = CommandMode::Position;
    c.position_rad = bad;
    CanFrame f;
    f.dlc = 8;
    EXPECT_EQ(encodeCommand(3, c, f), Status::NotFinite);
    EXPECT_EQ(f.dlc, 0);  // nothing that could be sent
    c.position_rad = 0.2;
    c.torque_ff_Nm = bad;  // torque is not clipped from infinity either
    EXPECT_EQ(encodeCommand(3, c, f), Status::NotFinite);
    EXPECT_EQ(f.dlc, 0);
  }
  CyclicCommand c;
  c.mode = CommandMode::Position;
  c.hold_current_position = true;
  c.position_rad = kNaN;  // a NaN reaching the encoder is reported even when ignored
  CanFrame f;
  EXPECT_EQ(encodeCommand(3, c, f), Status::NotFinite);
}

TEST(CanNonFinite, SafeStateCommandsIgnoreTheirInputs) {
  // The safe state must be sendable exactly when upstream produced garbage.
  for (CommandMode m : {CommandMode::DampedHold, CommandMode::ZeroTorqueDamping, CommandMode::Off}) {
    CyclicCommand c;
    c.mode = m;
    c.position_rad = kNaN;
    c.torque_ff_Nm = kInf;
    CanFrame f;
    ASSERT_EQ(encodeCommand(3, c, f), Status::Ok);
    CyclicCommand d;
    ASSERT_EQ(decodeCommand(f, 3, d), Status::Ok);
    EXPECT_EQ(d.mode, m);
    EXPECT_EQ(d.torque_ff_Nm, 0.0);
  }
}

TEST(CanNonFinite, EveryOtherEncoderRefuses) {
  CanFrame f;
  CyclicFeedback fb;
  fb.velocity_rad_s = kNaN;
  EXPECT_EQ(encodeFeedback(1, fb, f), Status::NotFinite);
  fb.velocity_rad_s = 0.0;
  fb.position_rad = -kInf;
  EXPECT_EQ(encodeFeedback(1, fb, f), Status::NotFinite);
  SlowFeedback s;
  s.torque_Nm = kInf;
  EXPECT_EQ(encodeSlowFeedback(1, s, f), Status::NotFinite);
  s.torque_Nm = 0.0;
  s.supply_voltage_V = kNaN;
  EXPECT_EQ(encodeSlowFeedback(1, s, f), Status::NotFinite);
  SensorTriple t;
  t.value[1] = kNaN;
  EXPECT_EQ(encodeSensor(1, SensorQuantity::Torque, t, f), Status::NotFinite);
  const double q[4] = {1.0, 0.0, kNaN, 0.0};
  EXPECT_EQ(encodeOrientation(1, q, 0, 0, f), Status::NotFinite);
  const double not_unit[4] = {1.0, 0.1, 0.0, 0.0};
  EXPECT_EQ(encodeOrientation(1, not_unit, 0, 0, f), Status::OutOfRange);
  ConfigRequest r;
  EXPECT_EQ(makeConfigWrite(ConfigParam::Kp, kNaN, 0, r), Status::NotFinite);
  EXPECT_EQ(makeConfigWrite(ConfigParam::Kp, kInf, 0, r), Status::NotFinite);
  EXPECT_EQ(f.dlc, 0);
}

// ---- integrity -------------------------------------------------------------------------
std::vector<CanFrame> goldenFrames() {
  return {
      frameOf(0x103, {0x79, 0x16, 0xFA, 0xFF, 0xD2, 0x04, 0x52, 0x72}),
      frameOf(0x103, {0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x62, 0x17}),
      frameOf(0x103, {0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x70, 0xE0}),
      frameOf(0x183, {0x47, 0x18, 0xFA, 0xFF, 0xF4, 0x01, 0x52, 0x82}),
      frameOf(0x283, {0x29, 0xEE, 0x29, 0x26, 0x00, 0xC0, 0x92, 0x2B}),
      frameOf(0x703, {0x02, 0x01, 0x01, 0x01, 0x40, 0xE2, 0x01, 0xEB}),
      frameOf(0x000, {0x01, 0x21, 0x00, 0x00, 0x00, 0x00, 0x00, 0x4F}),
      frameOf(0x603, {0x01, 0x07, 0x11, 0x98, 0x3A, 0x00, 0x00, 0xB1}),
      frameOf(0x583, {0x41, 0x06, 0x12, 0xEC, 0x2C, 0x00, 0x00, 0x2E}),
      frameOf(0x220, {0x7B, 0x00, 0xD3, 0xFF, 0x54, 0x07, 0x30, 0x44}),
      frameOf(0x230, {0x28, 0x0B, 0x00, 0x00, 0x00, 0x00, 0x7C, 0x58}),
      frameOf(0x3B0, {0x3C, 0x00, 0xE7, 0xFF, 0x29, 0x13, 0x70, 0x78}),
  };
}

// Decodes a frame with the decoder its identifier selects.
Status decodeAny(const CanFrame& f) {
  uint8_t node = 0;
  switch (classify(f.id, node)) {
    case FrameKind::Command: { CyclicCommand c; return decodeCommand(f, node, c); }
    case FrameKind::Feedback: { CyclicFeedback c; return decodeFeedback(f, node, c); }
    case FrameKind::SlowFeedback: { SlowFeedback c; return decodeSlowFeedback(f, node, c); }
    case FrameKind::Heartbeat: { Heartbeat c; return decodeHeartbeat(f, node, c); }
    case FrameKind::EStop: { EStop c; return decodeEStop(f, c); }
    case FrameKind::Sync: { uint8_t t; return decodeSync(f, t); }
    case FrameKind::ConfigRequest: { ConfigRequest c; return decodeConfigRequest(f, node, c); }
    case FrameKind::ConfigResponse: { ConfigResponse c; return decodeConfigResponse(f, node, c); }
    case FrameKind::SensorA:
      if (node == 48) { double q[4]; uint8_t c, s; return decodeOrientation(f, node, q, c, s); }
      { SensorTriple t; return decodeSensor(f, node, SensorQuantity::Force, t); }
    case FrameKind::SensorB: { SensorTriple t; return decodeSensor(f, node, SensorQuantity::Torque, t); }
    case FrameKind::SensorC: { SensorTriple t; return decodeSensor(f, node, SensorQuantity::LinearAcceleration, t); }
    case FrameKind::Unknown: break;
  }
  return Status::BadId;
}

TEST(CanIntegrity, GoldenFramesDecode) {
  for (const CanFrame& f : goldenFrames()) EXPECT_EQ(decodeAny(f), Status::Ok) << std::hex << f.id;
}

TEST(CanIntegrity, EverySingleAndDoubleBitFlipIsDetected) {
  for (const CanFrame& golden : goldenFrames()) {
    for (int i = 0; i < 64; ++i) {
      CanFrame f = golden;
      f.data[i / 8] ^= static_cast<uint8_t>(1u << (i % 8));
      EXPECT_EQ(decodeAny(f), Status::BadCrc) << std::hex << golden.id << " bit " << std::dec << i;
      for (int j = i + 1; j < 64; ++j) {
        CanFrame g = f;
        g.data[j / 8] ^= static_cast<uint8_t>(1u << (j % 8));
        EXPECT_EQ(decodeAny(g), Status::BadCrc) << std::hex << golden.id << " bits " << i << "," << j;
      }
    }
  }
}

TEST(CanIntegrity, MisaddressedFramesFailTheDataIdCheck) {
  CyclicCommand c;
  c.mode = CommandMode::Position;
  c.position_rad = 0.7;
  CanFrame f;
  ASSERT_EQ(encodeCommand(3, c, f), Status::Ok);
  // Another node's identifier (one bit of the ID flipped): the payload's CRC does not match.
  for (int bit = 0; bit < 7; ++bit) {
    CanFrame g = f;
    g.id ^= 1u << bit;
    uint8_t node = 0;
    ASSERT_EQ(classify(g.id, node), FrameKind::Command);
    if (!validNode(node)) continue;
    CyclicCommand d;
    EXPECT_EQ(decodeCommand(g, node, d), Status::BadCrc) << "node " << int(node);
  }
  // The same bytes presented as feedback of that node.
  CanFrame g = f;
  g.id = kFnFeedback + 3;
  CyclicFeedback fb;
  EXPECT_EQ(decodeFeedback(g, 3, fb), Status::BadCrc);
}

TEST(CanIntegrity, WrongLengthAndWrongId) {
  CanFrame f = goldenFrames()[0];
  CyclicCommand c;
  for (uint8_t dlc = 0; dlc <= 15; ++dlc) {
    if (dlc == 8) continue;
    CanFrame g = f;
    g.dlc = dlc;
    EXPECT_EQ(decodeCommand(g, 3, c), Status::BadLength) << int(dlc);
  }
  EXPECT_EQ(decodeCommand(f, 4, c), Status::BadId);
  EXPECT_EQ(decodeCommand(f, 0, c), Status::BadId);
  EXPECT_EQ(decodeCommand(f, 128, c), Status::BadId);
  CyclicFeedback fb;
  EXPECT_EQ(decodeFeedback(f, 3, fb), Status::BadId);  // a command is not feedback
  CanFrame sync;
  encodeSync(1, sync);
  sync.dlc = 8;
  uint8_t tick = 0;
  EXPECT_EQ(decodeSync(sync, tick), Status::BadLength);
  CyclicCommand good;
  good.mode = CommandMode::DampedHold;
  EXPECT_EQ(encodeCommand(0, good, f), Status::BadId);
  EXPECT_EQ(encodeCommand(128, good, f), Status::BadId);
  EXPECT_EQ(f.dlc, 0);
}

TEST(CanIntegrity, ReservedFieldsAreRejected) {
  const CanFrame base = goldenFrames()[0];  // Position command, counter 5
  CyclicCommand c;
  CanFrame f = base;
  f.data[6] |= 0x01;  // reserved bit
  EXPECT_EQ(decodeCommand(resealed(f), 3, c), Status::BadField);
  f = base;
  f.data[6] = static_cast<uint8_t>((f.data[6] & 0xF1) | (5 << 1));  // mode 5
  EXPECT_EQ(decodeCommand(resealed(f), 3, c), Status::BadField);
  f = base;
  f.data[6] = static_cast<uint8_t>((f.data[6] & 0x0F) | 0xF0);  // counter 15
  EXPECT_EQ(decodeCommand(resealed(f), 3, c), Status::BadField);
  f = base;
  f.data[4] = 0x00;
  f.data[5] = 0x80;  // tau_ff = -32768
  EXPECT_EQ(decodeCommand(resealed(f), 3, c), Status::BadField);
  // A damped-hold command that carries a setpoint would mean two things: rejected.
  f = goldenFrames()[2];
  f.data[0] = 0x01;
  EXPECT_EQ(decodeCommand(resealed(f), 3, c), Status::BadField);
  f = goldenFrames()[2];
  f.data[4] = 0x01;
  EXPECT_EQ(decodeCommand(resealed(f), 3, c), Status::BadField);
  // E-stop: reserved bytes must be zero.
  f = goldenFrames()[6];
  f.data[5] = 1;
  EStop e;
  EXPECT_EQ(decodeEStop(resealed(f), e), Status::BadField);
  // Config: Read with a value, Clear with a parameter, unknown parameter.
  ConfigRequest r;
  r.op = ConfigOp::Read;
  r.param = ConfigParam::Kp;
  r.value_raw = 5;
  EXPECT_EQ(encodeConfigRequest(3, r, f), Status::BadField);
  r.op = ConfigOp::Clear;
  r.value_raw = 0;
  EXPECT_EQ(encodeConfigRequest(3, r, f), Status::BadField);
  f = goldenFrames()[7];
  f.data[1] = 0x40;
  EXPECT_EQ(decodeConfigRequest(resealed(f), 3, r), Status::BadField);
  // Orientation component beyond 1/sqrt 2 cannot come from the encoder.
  f = goldenFrames()[10];
  f.data[0] = 0x00;
  f.data[1] = 0x60;  // 24576 / 32768 = 0.75
  double q[4];
  uint8_t counter = 0;
  uint8_t status = 0;
  EXPECT_EQ(decodeOrientation(resealed(f), 48, q, counter, status), Status::BadField);
}

TEST(CanIntegrity, ClassifyCoversTheIdMap) {
  uint8_t node = 99;
  EXPECT_EQ(classify(0x000, node), FrameKind::EStop);
  EXPECT_EQ(node, 0);
  EXPECT_EQ(classify(0x080, node), FrameKind::Sync);
  EXPECT_EQ(classify(0x17F, node), FrameKind::Command);
  EXPECT_EQ(node, 127);
  EXPECT_EQ(classify(0x181, node), FrameKind::Feedback);
  EXPECT_EQ(classify(0x2A0, node), FrameKind::SlowFeedback);
  EXPECT_EQ(classify(0x5FF, node), FrameKind::ConfigResponse);
  EXPECT_EQ(classify(0x601, node), FrameKind::ConfigRequest);
  EXPECT_EQ(classify(0x77F, node), FrameKind::Heartbeat);
  EXPECT_EQ(classify(0x100, node), FrameKind::Unknown);  // node 0 is not a node
  EXPECT_EQ(classify(0x401, node), FrameKind::Unknown);
  EXPECT_EQ(classify(0x800, node), FrameKind::Unknown);  // not an 11-bit ID
}

// ---- counters --------------------------------------------------------------------------
TEST(CanCounter, InOrderWrapsWithoutComplaint) {
  CounterTracker t;
  uint8_t c = 9;
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(t.accept(c), Status::Ok) << i;
    c = nextCounter(c);
  }
  EXPECT_EQ(t.acceptedCount(), 100u);
  EXPECT_EQ(t.gapCount(), 0u);
  EXPECT_EQ(nextCounter(14), 0);  // 15 is skipped
}

TEST(CanCounter, GapsAndDuplicates) {
  CounterTracker t;
  EXPECT_EQ(t.accept(13), Status::Ok);
  EXPECT_EQ(t.accept(13), Status::Duplicate);
  EXPECT_EQ(t.last(), 13);
  EXPECT_EQ(t.accept(14), Status::Ok);
  EXPECT_EQ(t.accept(2), Status::CounterGap);  // 0 and 1 lost across the wrap
  EXPECT_EQ(t.lostCount(), 2u);
  EXPECT_EQ(t.accept(3), Status::Ok);
  EXPECT_EQ(t.accept(2), Status::CounterGap);  // 14 ahead: indistinguishable from 13 lost
  EXPECT_EQ(t.lostCount(), 15u);
  EXPECT_EQ(t.accept(kCounterNone), Status::BadField);
  EXPECT_EQ(t.last(), 2);
  EXPECT_EQ(t.duplicateCount(), 1u);
  EXPECT_EQ(t.gapCount(), 2u);
  t.reset();
  EXPECT_EQ(t.accept(2), Status::Ok);  // a fresh stream starts anywhere
  EXPECT_EQ(counterDistance(14, 0), 1);
  EXPECT_EQ(counterDistance(3, 3), 0);
}

TEST(CanCounter, CommandEchoTracksTheCommandStream) {
  // Servo side: the echo in feedback is the counter of the last applied command; the host
  // sees a duplicate echo when its command of this tick did not arrive.
  CounterTracker host_echo;
  uint8_t counter = 0;
  int duplicates = 0;
  for (int tick = 0; tick < 30; ++tick) {
    const bool command_lost = (tick == 10 || tick == 20);
    if (!command_lost) {
      CyclicCommand c;
      c.mode = CommandMode::Position;
      c.position_rad = 0.01 * tick;
      c.counter = counter;
      CanFrame f;
      ASSERT_EQ(encodeCommand(7, c, f), Status::Ok);
      CyclicCommand applied;
      ASSERT_EQ(decodeCommand(f, 7, applied), Status::Ok);
      CyclicFeedback fb;
      fb.command_echo = applied.counter;
      fb.state = ServoState::Position;
      ASSERT_EQ(encodeFeedback(7, fb, f), Status::Ok);
      CyclicFeedback seen;
      ASSERT_EQ(decodeFeedback(f, 7, seen), Status::Ok);
      const Status s = host_echo.accept(seen.command_echo);
      EXPECT_TRUE(s == Status::Ok || s == Status::CounterGap);
    } else {
      if (host_echo.accept(host_echo.last()) == Status::Duplicate) ++duplicates;
    }
    counter = nextCounter(counter);
  }
  EXPECT_EQ(duplicates, 2);
  EXPECT_EQ(host_echo.gapCount(), 2u);  // the echo after each loss skips one counter
}

}  // namespace
}  // namespace softwalk::hal::can
