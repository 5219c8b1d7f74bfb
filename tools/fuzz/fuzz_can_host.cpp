// libFuzzer target over what the CAN bus can bring the host: the protocol's decoders and
// the CAN HAL's host rules (hal/can/PROTOCOL.md section 8) under any sequence of frames.
//
// Each input is a fresh rig: a CanHal over socketpairs (two buses; servos j0, j1 on bus 0
// nodes 1, 2 and j2 on bus 1 node 1; an F/T node 32 and an IMU node 48 on bus 0), brought
// up against scripted servos that answer the handshake. Then the input is a program, one
// operation per byte (its arguments follow it):
//   raw frame (any id, dlc 0..15, payload), sealed frame (a protocol id, the right length
//   and CRC, any payload), fresh feedback (encoded, echoing the last command: the path the
//   values take), sensor frames, error frames (bus-off...), the servos' turn (they read the
//   host's commands and SYNC), read(), write() with any command (NaN included), time passing,
//   a whole nominal tick, deactivate().
// Byte 0 = 0xFF instead selects the codec alone (below).
// Oracles: every sealed frame that decodes re-encodes to the same bytes (the codec has one
// wire form per value); a read() or write() returns a status and never throws; a joint read
// as valid has finite values; the counters never go negative.
#include "fuzz_support.hpp"

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/frame_link.hpp"
#include "softwalk/hal/can/protocol.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace softwalk::hal;
using namespace softwalk::hal::can;
using softwalk::fuzz::Bytes;
using softwalk::fuzz::fuzzValue;
using softwalk::fuzz::oracleFailed;
constexpr const char* kTarget = "fuzz_can_host";

bool sameFrame(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.dlc != b.dlc) return false;
  for (int i = 0; i < a.dlc && i < 8; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

void expectSame(const CanFrame& wire, Status encoded, const CanFrame& again, const char* what) {
  if (!frameWritten(encoded)) oracleFailed(kTarget, what, "a decoded value does not encode");
  if (!sameFrame(wire, again)) oracleFailed(kTarget, what, "re-encoding gives other bytes");
}

/// The codec oracle: decode the frame as every type its id can be, re-encode what decodes.
void roundTrip(const CanFrame& f) {
  uint8_t node = 0;
  const FrameKind kind = classify(f.id, node);
  CanFrame again;
  switch (kind) {
    case FrameKind::Command: {
      CyclicCommand c;
      if (decodeCommand(f, node, c) == Status::Ok) expectSame(f, encodeCommand(node, c, again), again, "command");
      break;
    }
    case FrameKind::Feedback: {
      CyclicFeedback fb;
      if (decodeFeedback(f, node, fb) == Status::Ok) expectSame(f, encodeFeedback(node, fb, again), again, "feedback");
      break;
    }
    case FrameKind::SlowFeedback: {
      SlowFeedback s;
      if (decodeSlowFeedback(f, node, s) == Status::Ok)
        expectSame(f, encodeSlowFeedback(node, s, again), again, "slow feedback");
      break;
    }
    case FrameKind::Heartbeat: {
      Heartbeat h;
      if (decodeHeartbeat(f, node, h) == Status::Ok) expectSame(f, encodeHeartbeat(node, h, again), again, "heartbeat");
      break;
    }
    case FrameKind::ConfigRequest: {
      ConfigRequest r;
      if (decodeConfigRequest(f, node, r) == Status::Ok)
        expectSame(f, encodeConfigRequest(node, r, again), again, "config request");
      break;
    }
    case FrameKind::ConfigResponse: {
      ConfigResponse r;
      if (decodeConfigResponse(f, node, r) == Status::Ok)
        expectSame(f, encodeConfigResponse(node, r, again), again, "config response");
      break;
    }
    case FrameKind::EStop: {
      EStop e;
      if (decodeEStop(f, e) == Status::Ok) expectSame(f, encodeEStop(e, again), again, "e-stop");
      break;
    }
    case FrameKind::Sync: {
      uint8_t tick = 0;
      if (decodeSync(f, tick) == Status::Ok) expectSame(f, encodeSync(tick, again), again, "sync");
      break;
    }
    case FrameKind::SensorA: {
      SensorTriple s;
      if (decodeSensor(f, node, SensorQuantity::Force, s) == Status::Ok)
        expectSame(f, encodeSensor(node, SensorQuantity::Force, s, again), again, "force");
      double q[4];
      uint8_t counter = 0, status = 0;
      if (decodeOrientation(f, node, q, counter, status) == Status::Ok) {
        const double norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        if (!std::isfinite(norm2) || std::fabs(norm2 - 1.0) > 1e-3)
          oracleFailed(kTarget, "orientation", "a decoded quaternion is not a unit one");
      }
      break;
    }
    case FrameKind::SensorB: {
      SensorTriple s;
      for (SensorQuantity q : {SensorQuantity::Torque, SensorQuantity::AngularVelocity})
        if (decodeSensor(f, node, q, s) == Status::Ok) expectSame(f, encodeSensor(node, q, s, again), again, "sensor B");
      break;
    }
    case FrameKind::SensorC: {
      SensorTriple s;
      if (decodeSensor(f, node, SensorQuantity::LinearAcceleration, s) == Status::Ok)
        expectSame(f, encodeSensor(node, SensorQuantity::LinearAcceleration, s, again), again, "acceleration");
      break;
    }
    case FrameKind::Unknown: break;
  }
}

class StepClock final : public Clock {
 public:
  int64_t nowNs() const override { return now; }
  int64_t now = 1'000'000'000;
};

/// Servos that answer the handshake and echo commands, as PROTOCOL.md says (the same
/// behaviour as the CAN HAL tests' scripted servos).
struct Servos {
  struct Node {
    int bus;
    uint8_t node;
    uint8_t last_counter = kCounterNone;
    ServoState state = ServoState::Off;
  };
  std::vector<Node> nodes{{0, 1}, {0, 2}, {1, 1}};
  std::vector<FrameLink> device = std::vector<FrameLink>(2);
  uint8_t sensor_counter = 0;
  uint8_t slow_counter = 0;
  bool synced = false;

  Node* find(int bus, uint8_t node) {
    for (Node& n : nodes)
      if (n.bus == bus && n.node == node) return &n;
    return nullptr;
  }
  void send(int bus, const CanFrame& f) { device[static_cast<size_t>(bus & 1)].send(f); }

  void pump() {
    CanFrame f;
    uint32_t ec = 0;
    for (int bus = 0; bus < 2; ++bus) {
      while (device[static_cast<size_t>(bus)].receive(f, ec) == IoResult::Frame) {
        uint8_t node = 0;
        const FrameKind kind = classify(f.id, node);
        if (kind == FrameKind::Sync) synced = true;
        if (kind == FrameKind::EStop)
          for (Node& n : nodes)
            if (n.bus == bus) n.state = ServoState::EStopHold;
        Node* n = find(bus, node);
        if (n == nullptr) continue;
        if (kind == FrameKind::ConfigRequest) {
          ConfigRequest req;
          if (decodeConfigRequest(f, node, req) != Status::Ok) continue;
          ConfigResponse resp;
          resp.op = req.op;
          resp.param = req.param;
          resp.transaction = req.transaction;
          resp.value_raw = req.value_raw;
          CanFrame r;
          if (encodeConfigResponse(node, resp, r) == Status::Ok) send(bus, r);
          if (req.op == ConfigOp::Clear) {
            n->state = ServoState::Ready;
            Heartbeat hb;
            hb.state = n->state;
            if (encodeHeartbeat(node, hb, r) == Status::Ok) send(bus, r);
          }
        } else if (kind == FrameKind::Command) {
          CyclicCommand c;
          if (decodeCommand(f, node, c) != Status::Ok) continue;
          n->last_counter = c.counter;
          if (n->state == ServoState::Ready) n->state = ServoState::Position;
        }
      }
    }
    if (synced) answerSync(0.1, 0.0);
  }
  /// Every servo's feedback to the last SYNC, and the sensors' sample.
  void answerSync(double q, double dq) {
    synced = false;
    CanFrame f;
    for (const Node& n : nodes) {
      CyclicFeedback fb;
      fb.position_rad = q;
      fb.velocity_rad_s = dq;
      fb.command_echo = n.last_counter;
      fb.state = n.state;
      if (encodeFeedback(n.node, fb, f) == Status::Ok) send(n.bus, f);
      SlowFeedback sf;
      sf.counter = slow_counter;
      sf.state = n.state;
      if (encodeSlowFeedback(n.node, sf, f) == Status::Ok) send(n.bus, f);
    }
    slow_counter = nextCounter(slow_counter);
    SensorTriple force, torque, gyro, accel;
    force.value[2] = 190.0;
    accel.value[2] = 9.81;
    force.counter = torque.counter = gyro.counter = accel.counter = sensor_counter;
    if (encodeSensor(32, SensorQuantity::Force, force, f) == Status::Ok) send(0, f);
    if (encodeSensor(32, SensorQuantity::Torque, torque, f) == Status::Ok) send(0, f);
    const double wxyz[4] = {1.0, 0.0, 0.0, 0.0};
    if (encodeOrientation(48, wxyz, sensor_counter, 0, f) == Status::Ok) send(0, f);
    if (encodeSensor(48, SensorQuantity::AngularVelocity, gyro, f) == Status::Ok) send(0, f);
    if (encodeSensor(48, SensorQuantity::LinearAcceleration, accel, f) == Status::Ok) send(0, f);
    sensor_counter = nextCounter(sensor_counter);
  }
};

struct Rig {
  StepClock clock;
  Servos servos;
  std::unique_ptr<CanHal> hal;
  HalDescription desc;
  RobotState state;
  JointCommand command, applied;

  bool up() {
    CanHalOptions o;
    o.map.buses = {{"b0", "vcan_a"}, {"b1", "vcan_b"}};
    o.map.joints = {{"j0", 0, 1}, {"j1", 0, 2}, {"j2", 1, 1}};
    o.map.sensors = {{"ft", SensorKind::ForceTorque, "ft_frame", 0, 32}, {"imu", SensorKind::Imu, "imu_frame", 0, 48}};
    ServoSettings s;
    s.kp_Nm_per_rad = 3000;
    s.kd_Nms_per_rad = 30;
    s.hold_kd_Nms_per_rad = 30;
    s.torque_limit_Nm = 100;
    o.servos = {{"j0", s}, {"j1", s}, {"j2", s}};
    o.clock = &clock;
    o.handshake_timeout_s = 0.2;
    o.wait_hook = [this] { servos.pump(); };
    hal = std::make_unique<CanHal>(o);
    std::vector<FrameLink> host(2);
    std::string error;
    for (size_t b = 0; b < 2; ++b)
      if (!makeFramePair(host[b], servos.device[b], "b", error)) oracleFailed(kTarget, "socketpair", error.c_str());
    hal->useLinks(std::move(host));
    desc.joint_names = {"j0", "j1", "j2"};
    desc.ft_sensor_frames = {"ft_frame"};
    desc.imu_frame = "imu_frame";
    desc.control_period_s = 0.005;
    state.resize(3, 1);
    command.resize(3);
    applied.resize(3);
    if (hal->init(desc) != HalStatus::Ok) oracleFailed(kTarget, "init", hal->lastError());
    if (hal->configure() != HalStatus::Ok) oracleFailed(kTarget, "configure", hal->lastError());
    if (hal->activate() != HalStatus::Ok) oracleFailed(kTarget, "activate", hal->lastError());
    return true;
  }

  void read() {
    try {
      (void)hal->read(state);
    } catch (...) {
      oracleFailed(kTarget, "read() threw");
    }
    for (int j = 0; j < 3; ++j) {
      if (!state.joint_valid[j]) continue;
      if (!std::isfinite(state.joint_position[j]) || !std::isfinite(state.joint_velocity[j]) ||
          !std::isfinite(state.joint_torque[j]))
        oracleFailed(kTarget, "a joint read as valid has a non-finite value");
    }
    for (const ForceTorqueSample& ft : state.force_torque)
      if (ft.valid && !(ft.force_sensor.allFinite() && ft.torque_sensor.allFinite()))
        oracleFailed(kTarget, "a valid F/T sample has a non-finite value");
    if (state.imu.valid && !(state.imu.angular_velocity_imu.allFinite() &&
                             state.imu.linear_acceleration_imu.allFinite() &&
                             std::isfinite(state.imu.orientation_world_imu.norm())))
      oracleFailed(kTarget, "a valid IMU sample has a non-finite value");
    for (const JointCounters& c : hal->jointCounters())
      if (c.bad_crc < 0 || c.duplicates < 0 || c.late < 0 || c.feedback_frames < 0)
        oracleFailed(kTarget, "a joint counter went negative");
  }

  void write() {
    try {
      (void)hal->write(command, applied);
    } catch (...) {
      oracleFailed(kTarget, "write() threw");
    }
  }
};

const uint32_t kFunctionCodes[] = {kIdEStop, kIdSync, kFnCommand, kFnFeedback, kFnSensorA, kFnSlowFeedback,
                                   kFnSensorB, kFnSensorC, kFnConfigResponse, kFnConfigRequest, kFnHeartbeat};
const uint8_t kNodes[] = {1, 2, 32, 48};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Byte 0 = 0xFF: the codec alone, no rig (a thousand times faster): the rest is frames
  // of 11 bytes (id, dlc, payload), each decoded as every type its id can be.
  if (size > 0 && data[0] == 0xFF) {
    Bytes in(data + 1, size - 1);
    while (in.left() >= 11) {
      CanFrame f;
      f.id = in.u16() & 0x7FFu;
      f.dlc = in.u8() % 9;
      in.copy(f.data, 8);
      roundTrip(f);
    }
    return 0;
  }
  Rig rig;
  rig.up();
  Bytes in(data, size);
  int ops = 0;
  while (!in.empty() && ops++ < 4096) {
    const uint8_t op = in.u8();
    const int bus = op >> 7;
    switch (op % 12) {
      case 0: {  // any record
        CanFrame f;
        f.id = in.u16() & 0x7FFu;
        f.dlc = in.u8() % 16;
        in.copy(f.data, 8);
        roundTrip(f);
        rig.servos.send(bus, f);
        break;
      }
      case 1: {  // a protocol id, length and CRC right, any payload
        CanFrame f;
        const uint8_t pick = in.u8();
        const uint8_t node = (pick & 0x80) ? (in.u8() & 0x7F) : kNodes[pick % 4];
        f.id = kFunctionCodes[(pick >> 2) % 11] + ((pick >> 2) % 11 < 2 ? 0 : node);
        f.dlc = 8;
        in.copy(f.data, 7);
        f.data[7] = frameCrc(f.id, f.data, 7);
        roundTrip(f);
        rig.servos.send(bus, f);
        break;
      }
      case 2: {  // fresh feedback with any values
        Servos::Node& n = rig.servos.nodes[in.u8() % 3];
        CyclicFeedback fb;
        const uint8_t flags = in.u8();
        fb.position_valid = (flags & 1) == 0;
        fb.velocity_valid = (flags & 2) == 0;
        fb.position_rad = static_cast<int32_t>(in.u32()) * kPositionLsbRad;
        fb.velocity_rad_s = fuzzValue(in);
        fb.command_echo = (flags & 4) ? static_cast<uint8_t>(in.u8() % 16) : n.last_counter;
        fb.state = static_cast<ServoState>((flags >> 3) % 8);
        CanFrame f;
        if (frameWritten(encodeFeedback(n.node, fb, f))) {
          roundTrip(f);
          rig.servos.send(n.bus, f);
        }
        break;
      }
      case 3: {  // slow feedback and heartbeat with any values
        Servos::Node& n = rig.servos.nodes[in.u8() % 3];
        SlowFeedback s;
        s.torque_Nm = fuzzValue(in);
        s.fault_bits = in.u8();
        s.counter = in.u8() % 15;
        s.state = static_cast<ServoState>(in.u8() % 8);
        s.motor_temperature_C = static_cast<int8_t>(in.u8());
        s.supply_voltage_V = in.u8() * 0.25;
        CanFrame f;
        if (frameWritten(encodeSlowFeedback(n.node, s, f))) rig.servos.send(n.bus, f);
        Heartbeat h;
        h.state = s.state;
        h.fault_code = in.u16();
        h.protocol_version = in.u8() % 3;
        if (frameWritten(encodeHeartbeat(n.node, h, f))) rig.servos.send(n.bus, f);
        break;
      }
      case 4: {  // sensor frames with any values
        SensorTriple s;
        for (double& v : s.value) v = fuzzValue(in);
        s.counter = in.u8() % 16;
        s.status = in.u8() & 0x0F;
        const auto q = static_cast<SensorQuantity>(in.u8() % 5);
        const uint8_t node = (q == SensorQuantity::Force || q == SensorQuantity::Torque) ? 32 : 48;
        CanFrame f;
        if (q == SensorQuantity::Orientation) {
          const double w[4] = {s.value[0], s.value[1], s.value[2], 1.0};
          if (frameWritten(encodeOrientation(node, w, s.counter % 15, s.status & 3, f))) rig.servos.send(0, f);
        } else if (frameWritten(encodeSensor(node, q, s, f))) {
          rig.servos.send(0, f);
        }
        break;
      }
      case 5:
        rig.servos.device[static_cast<size_t>(bus)].sendErrorFrame(in.u32());
        break;
      case 6: rig.servos.pump(); break;
      case 7: rig.read(); break;
      case 8: {
        softwalk::fuzz::fuzzCommand(in, rig.command);
        rig.write();
        break;
      }
      case 9: rig.clock.now += static_cast<int64_t>(in.u16()) * 1000; break;
      case 10: {  // a nominal tick
        rig.clock.now += 5'000'000;
        rig.read();
        rig.command.mode = ServoMode::Position;
        rig.command.position.setConstant(0.1);
        rig.command.velocity_ff.setZero();
        rig.command.torque_ff.setZero();
        rig.write();
        rig.servos.pump();
        break;
      }
      default:
        try {
          (void)rig.hal->deactivate();
        } catch (...) {
          oracleFailed(kTarget, "deactivate() threw");
        }
        return 0;
    }
  }
  return 0;
}
