// The SocketCAN HAL over socketpairs against scripted servos written here with the codec:
// frame links, the configuration handshake, activation, cyclic exchange, and every host
// rule of PROTOCOL.md section 8 (stale after k missed replies, late and duplicate frames,
// CRC failures latching link errors, bus-off, the servo's own states and fault bits).
#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/frame_link.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace softwalk::hal::can {
namespace {

constexpr double kPeriod = 0.005;

// ---- frame links --------------------------------------------------------------------------

TEST(FrameLink, SocketPairCarriesFramesOneRecordAtATime) {
  FrameLink a, b;
  std::string error;
  ASSERT_TRUE(makeFramePair(a, b, "test", error)) << error;
  CanFrame f;
  uint32_t ec = 0;
  EXPECT_EQ(b.receive(f, ec), IoResult::Empty) << "non-blocking when nothing is there";
  for (int k = 0; k < 50; ++k) {
    CanFrame out;
    out.id = 0x100 + static_cast<uint32_t>(k);
    out.dlc = static_cast<uint8_t>(k % 9);
    for (int i = 0; i < 8; ++i) out.data[i] = static_cast<uint8_t>(k * 8 + i);
    ASSERT_EQ(a.send(out), IoResult::Frame);
  }
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(b.receive(f, ec), IoResult::Frame);
    EXPECT_EQ(f.id, 0x100u + static_cast<uint32_t>(k));
    EXPECT_EQ(f.dlc, k % 9);
    EXPECT_EQ(f.data[7], static_cast<uint8_t>(k * 8 + 7));
  }
  EXPECT_EQ(b.receive(f, ec), IoResult::Empty);
}

TEST(FrameLink, ErrorFramesAreReportedApartFromData) {
  FrameLink a, b;
  std::string error;
  ASSERT_TRUE(makeFramePair(a, b, "test", error)) << error;
  ASSERT_EQ(a.sendErrorFrame(error_class::kBusOff), IoResult::Frame);
  CanFrame f;
  uint32_t ec = 0;
  ASSERT_EQ(b.receive(f, ec), IoResult::ErrorFrame);
  EXPECT_EQ(ec, error_class::kBusOff);
}

TEST(FrameLink, PeerClosedIsAFailureNotABlock) {
  FrameLink a, b;
  std::string error;
  ASSERT_TRUE(makeFramePair(a, b, "test", error)) << error;
  a.close();
  CanFrame f;
  uint32_t ec = 0;
  EXPECT_EQ(b.receive(f, ec), IoResult::Failed);
  EXPECT_EQ(b.send(f), IoResult::Failed);
}

TEST(FrameLink, OpeningARealInterfaceFailsWithAClearMessageWhenItCannot) {
  FrameLink link;
  std::string error;
  // This machine's kernel has no PF_CAN; on one that has, there is no "can_softwalk_x".
  EXPECT_FALSE(link.openSocketCan("can_sw_x9", error));
  const bool no_pf_can = error.find("no SocketCAN") != std::string::npos;
  const bool no_iface = error.find("no such CAN interface") != std::string::npos;
  EXPECT_TRUE(no_pf_can || no_iface) << error;
  EXPECT_FALSE(link.openSocketCan("an_interface_name_too_long", error));
  EXPECT_NE(error.find("characters"), std::string::npos) << error;
}

// ---- scripted servos ----------------------------------------------------------------------

/// Two servos on bus 0 (nodes 1, 2), one on bus 1 (node 1), an F/T node and an IMU node
/// on bus 0. They answer configuration, and at SYNC send feedback with the echo of the
/// last command received, as PROTOCOL.md says, unless the script says otherwise.
struct Servos {
  struct Node {
    Node(int b, uint8_t n) : bus(b), node(n) {}
    int bus;
    uint8_t node;
    uint8_t last_counter = kCounterNone;
    CyclicCommand last;
    int commands = 0;
    ServoState state = ServoState::Off;
    uint8_t fault_bits = 0;
    double q = 0.1;
    // script
    bool silent = false;       ///< no feedback
    bool duplicate = false;    ///< feedback twice
    bool corrupt = false;      ///< feedback with a bad CRC
    bool freeze_echo = false;  ///< keep echoing an old counter
    bool late_first = false;   ///< before each feedback, a late one (the previous echo)
    uint8_t previous_counter = kCounterNone;
    bool answer_config = true;
    ConfigResult result = ConfigResult::Ok;
  };
  std::vector<Node> nodes{{0, 1}, {0, 2}, {1, 1}};
  std::vector<FrameLink> device;
  uint8_t slow_counter = 0;
  uint8_t sensor_counter = 0;
  int syncs = 0;

  Node* find(int bus, uint8_t node) {
    for (Node& n : nodes)
      if (n.bus == bus && n.node == node) return &n;
    return nullptr;
  }
  void send(int bus, const CanFrame& f) { device[static_cast<size_t>(bus)].send(f); }

  void pump() {
    CanFrame f;
    uint32_t ec = 0;
    bool synced = false;
    for (int bus = 0; bus < static_cast<int>(device.size()); ++bus) {
      while (device[static_cast<size_t>(bus)].receive(f, ec) == IoResult::Frame) {
        uint8_t node = 0;
        const FrameKind kind = classify(f.id, node);
        if (kind == FrameKind::Sync) {
          synced = true;
          continue;
        }
        if (kind == FrameKind::EStop) {
          for (Node& n : nodes)
            if (n.bus == bus) n.state = ServoState::EStopHold;
          continue;
        }
        Node* n = find(bus, node);
        if (!n) continue;
        if (kind == FrameKind::ConfigRequest) {
          ConfigRequest req;
          ASSERT_EQ(decodeConfigRequest(f, node, req), Status::Ok);
          if (!n->answer_config) continue;
          ConfigResponse resp;
          resp.op = req.op;
          resp.param = req.param;
          resp.transaction = req.transaction;
          resp.value_raw = req.value_raw;
          resp.result = req.op == ConfigOp::Clear ? ConfigResult::Ok : n->result;
          CanFrame r;
          ASSERT_EQ(encodeConfigResponse(node, resp, r), Status::Ok);
          send(bus, r);
          if (req.op == ConfigOp::Clear) {
            n->state = ServoState::Ready;
            Heartbeat hb;
            hb.state = n->state;
            ASSERT_EQ(encodeHeartbeat(node, hb, r), Status::Ok);
            send(bus, r);
          }
        } else if (kind == FrameKind::Command) {
          CyclicCommand c;
          ASSERT_EQ(decodeCommand(f, node, c), Status::Ok);
          n->last = c;
          ++n->commands;
          if (!n->freeze_echo) {
            n->previous_counter = n->last_counter;
            n->last_counter = c.counter;
          }
          if (n->state == ServoState::Ready) n->state = ServoState::Position;
        }
      }
    }
    if (synced) sync();
  }
  void sync() {
    ++syncs;
    CanFrame f;
    for (Node& n : nodes) {
      if (n.silent) continue;
      CyclicFeedback fb;
      fb.position_rad = n.q;
      fb.velocity_rad_s = 0.0;
      fb.state = n.state;
      if (n.late_first && n.previous_counter != kCounterNone) {
        fb.command_echo = n.previous_counter;  // a frame of the tick before, delayed
        fb.position_rad = -1.0;                // stale content: must not be used
        ASSERT_EQ(encodeFeedback(n.node, fb, f), Status::Ok);
        send(n.bus, f);
        fb.position_rad = n.q;
      }
      fb.command_echo = n.last_counter;
      ASSERT_EQ(encodeFeedback(n.node, fb, f), Status::Ok);
      if (n.corrupt) f.data[7] ^= 0x01;
      send(n.bus, f);
      if (n.duplicate) send(n.bus, f);
      SlowFeedback sf;
      sf.torque_Nm = 1.5;
      sf.fault_bits = n.fault_bits;
      sf.counter = slow_counter;
      sf.state = n.state;
      ASSERT_EQ(encodeSlowFeedback(n.node, sf, f), Status::Ok);
      send(n.bus, f);
    }
    slow_counter = nextCounter(slow_counter);
    // F/T node 32 and IMU node 48 on bus 0.
    SensorTriple force, torque, gyro, accel;
    force.value[2] = 190.0;
    torque.value[0] = 1.25;
    accel.value[2] = 9.81;
    force.counter = torque.counter = gyro.counter = accel.counter = sensor_counter;
    ASSERT_EQ(encodeSensor(32, SensorQuantity::Force, force, f), Status::Ok);
    send(0, f);
    ASSERT_EQ(encodeSensor(32, SensorQuantity::Torque, torque, f), Status::Ok);
    send(0, f);
    const double wxyz[4] = {1.0, 0.0, 0.0, 0.0};
    ASSERT_EQ(encodeOrientation(48, wxyz, sensor_counter, 0, f), Status::Ok);
    send(0, f);
    ASSERT_EQ(encodeSensor(48, SensorQuantity::AngularVelocity, gyro, f), Status::Ok);
    send(0, f);
    ASSERT_EQ(encodeSensor(48, SensorQuantity::LinearAcceleration, accel, f), Status::Ok);
    send(0, f);
    sensor_counter = nextCounter(sensor_counter);
  }
};

class StepClock final : public Clock {
 public:
  int64_t nowNs() const override {
    const int64_t t = now;
    now += advance_per_call;  // a slow write(): time passes between the frames
    return t;
  }
  mutable int64_t now = 1'000'000'000;
  int64_t advance_per_call = 0;
};

BusMap testMap() {
  BusMap m;
  m.buses = {{"b0", "vcan_a"}, {"b1", "vcan_b"}};
  m.joints = {{"j0", 0, 1}, {"j1", 0, 2}, {"j2", 1, 1}};
  m.sensors = {{"ft", SensorKind::ForceTorque, "ft_frame", 0, 32}, {"imu", SensorKind::Imu, "imu_frame", 0, 48}};
  return m;
}

struct Rig {
  Rig() {
    CanHalOptions o;
    o.map = testMap();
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
    servos.device.resize(2);
    std::string error;
    for (int b = 0; b < 2; ++b) EXPECT_TRUE(makeFramePair(host[static_cast<size_t>(b)], servos.device[static_cast<size_t>(b)], "b", error));
    hal->useLinks(std::move(host));
    desc.joint_names = {"j0", "j1", "j2"};
    desc.ft_sensor_frames = {"ft_frame"};
    desc.imu_frame = "imu_frame";
    desc.control_period_s = kPeriod;
    state.resize(3, 1);
    command.resize(3);
    applied.resize(3);
  }
  void up() {
    ASSERT_EQ(hal->init(desc), HalStatus::Ok) << hal->lastError();
    ASSERT_EQ(hal->configure(), HalStatus::Ok) << hal->lastError();
    ASSERT_EQ(hal->activate(), HalStatus::Ok) << hal->lastError();
  }
  /// read (the answers to the last SYNC), then write, then the servos answer.
  void tick() {
    clock.now += 5'000'000;
    ASSERT_EQ(hal->read(state), HalStatus::Ok) << hal->lastError();
    ASSERT_EQ(hal->write(command, applied), HalStatus::Ok) << hal->lastError();
    servos.pump();
  }
  StepClock clock;
  Servos servos;
  std::unique_ptr<CanHal> hal;
  HalDescription desc;
  RobotState state;
  JointCommand command, applied;
};

TEST(CanHal, HandshakeActivationAndCyclicExchange) {
  Rig rig;
  rig.up();
  // Activation sent "hold the current position" to every servo.
  for (const auto& n : rig.servos.nodes) {
    EXPECT_EQ(n.last.mode, CommandMode::Position);
    EXPECT_TRUE(n.last.hold_current_position);
  }
  rig.command.mode = ServoMode::Position;
  rig.command.position << 0.2, -0.3, 0.4;
  rig.command.torque_ff << 1.0, 0.0, 0.0;
  rig.command.velocity_ff << 0.5, 0.0, 0.0;
  for (int k = 0; k < 10; ++k) rig.tick();
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(rig.state.joint_valid[i]);
    EXPECT_EQ(rig.state.joint_status[static_cast<size_t>(i)], JointStatus::Ok);
    EXPECT_NEAR(rig.state.joint_position[i], 0.1, 1e-6);
    EXPECT_NEAR(rig.state.joint_torque[i], 1.5, 0.01);
  }
  EXPECT_NEAR(rig.servos.nodes[1].last.position_rad, -0.3, 1e-6);
  // The velocity feed-forward rides in the torque: 1.0 + kd 30 * 0.5 = 16 Nm.
  EXPECT_NEAR(rig.servos.nodes[0].last.torque_ff_Nm, 16.0, 0.01);
  EXPECT_TRUE(rig.state.force_torque[0].valid);
  EXPECT_NEAR(rig.state.force_torque[0].force_sensor.z(), 190.0, 0.05);
  EXPECT_NEAR(rig.state.force_torque[0].torque_sensor.x(), 1.25, 0.005);
  EXPECT_TRUE(rig.state.imu.valid);
  EXPECT_NEAR(rig.state.imu.linear_acceleration_imu.z(), 9.81, 0.002);
  // Commands carry advancing counters: one per tick per servo.
  EXPECT_EQ(rig.servos.nodes[2].commands, 11);
  for (const JointCounters& c : rig.hal->jointCounters()) {
    EXPECT_EQ(c.bad_crc + c.duplicates + c.late + c.stale_events, 0);
  }
  EXPECT_EQ(rig.hal->deactivate(), HalStatus::Ok);
}

TEST(CanHal, ConfigureFailsClearlyWhenAServoDoesNotAnswerOrRefuses) {
  {
    Rig rig;
    rig.servos.nodes[1].answer_config = false;
    ASSERT_EQ(rig.hal->init(rig.desc), HalStatus::Ok);
    EXPECT_EQ(rig.hal->configure(), HalStatus::Error);
    EXPECT_NE(std::string(rig.hal->lastError()).find("j1"), std::string::npos) << rig.hal->lastError();
  }
  {
    Rig rig;
    rig.servos.nodes[2].result = ConfigResult::Clamped;  // a gain not in effect as asked
    ASSERT_EQ(rig.hal->init(rig.desc), HalStatus::Ok);
    EXPECT_EQ(rig.hal->configure(), HalStatus::Error);
    EXPECT_NE(std::string(rig.hal->lastError()).find("refused parameter"), std::string::npos) << rig.hal->lastError();
  }
}

TEST(CanHal, InitRejectsJointsAndSensorsNotOnTheMap) {
  Rig rig;
  rig.desc.joint_names = {"j0", "nope"};
  EXPECT_EQ(rig.hal->init(rig.desc), HalStatus::Error);
  EXPECT_NE(std::string(rig.hal->lastError()).find("nope"), std::string::npos);
  Rig rig2;
  rig2.desc.imu_frame = "elsewhere";
  EXPECT_EQ(rig2.hal->init(rig2.desc), HalStatus::Error);
}

TEST(CanHal, JointStaleAfterKMissedRepliesAndBackWhenTheyResume) {
  Rig rig;
  rig.up();
  rig.command.position.setConstant(0.1);
  for (int k = 0; k < 3; ++k) rig.tick();
  rig.servos.nodes[1].silent = true;
  rig.tick();  // the read of this tick still had the last reply
  rig.tick();  // one missed
  EXPECT_TRUE(rig.state.joint_valid[1]) << "1 < stale_ticks = 2";
  rig.tick();
  EXPECT_FALSE(rig.state.joint_valid[1]);
  EXPECT_EQ(rig.state.joint_status[1], JointStatus::Stale);
  EXPECT_TRUE(rig.state.joint_valid[0]);
  EXPECT_EQ(rig.hal->jointCounters()[1].stale_events, 1);
  rig.servos.nodes[1].silent = false;
  rig.tick();
  rig.tick();
  EXPECT_TRUE(rig.state.joint_valid[1]);
  EXPECT_EQ(rig.state.joint_status[1], JointStatus::Ok);
}

TEST(CanHal, LateEchoIsNotFreshAndLatchesLinkErrors) {
  Rig rig;
  rig.up();
  for (int k = 0; k < 3; ++k) rig.tick();
  rig.servos.nodes[0].freeze_echo = true;  // the servo keeps answering to an old command
  for (int k = 0; k < 5; ++k) rig.tick();
  EXPECT_FALSE(rig.state.joint_valid[0]);
  EXPECT_GE(rig.hal->jointCounters()[0].late, 3);
  EXPECT_EQ(rig.state.joint_status[0], JointStatus::LinkErrors);
  rig.servos.nodes[0].freeze_echo = false;
  for (int k = 0; k < 5; ++k) rig.tick();
  EXPECT_TRUE(rig.state.joint_valid[0]);
  EXPECT_EQ(rig.state.joint_status[0], JointStatus::LinkErrors) << "latched until configure()";
}

TEST(CanHal, OneBadFrameIsNoiseAStreamIsAFault) {
  Rig rig;
  rig.up();
  for (int k = 0; k < 3; ++k) rig.tick();
  rig.servos.nodes[2].corrupt = true;
  rig.tick();
  rig.servos.nodes[2].corrupt = false;
  for (int k = 0; k < 5; ++k) rig.tick();
  EXPECT_EQ(rig.hal->jointCounters()[2].bad_crc, 1);
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::Ok);
  EXPECT_TRUE(rig.state.joint_valid[2]);
  rig.servos.nodes[2].corrupt = true;
  for (int k = 0; k < 3; ++k) rig.tick();
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::LinkErrors);
  EXPECT_FALSE(rig.state.joint_valid[2]);
}

TEST(CanHal, LinkErrorsLatchOnAnyWindowNotOnlyAlignedOnes) {
  // 3 errors within 200 reads latch, wherever the 200 reads start; 3 spread wider do not.
  {
    Rig rig;
    rig.up();
    for (int k = 0; k < 196; ++k) rig.tick();  // the burst straddles read 200
    rig.servos.nodes[2].corrupt = true;
    for (int k = 0; k < 3; ++k) rig.tick();
    rig.servos.nodes[2].corrupt = false;
    rig.tick();
    EXPECT_EQ(rig.hal->jointCounters()[2].bad_crc, 3);
    EXPECT_EQ(rig.state.joint_status[2], JointStatus::LinkErrors);
  }
  {
    Rig rig;
    rig.up();
    for (int burst = 0; burst < 3; ++burst) {
      rig.servos.nodes[2].corrupt = true;
      rig.tick();
      rig.servos.nodes[2].corrupt = false;
      for (int k = 0; k < 110; ++k) rig.tick();
    }
    EXPECT_EQ(rig.hal->jointCounters()[2].bad_crc, 3);
    EXPECT_EQ(rig.state.joint_status[2], JointStatus::Ok) << "3 errors over 222 reads: noise";
  }
}

TEST(CanHal, ALateFrameDoesNotCostTheFreshOne) {
  Rig rig;
  rig.up();
  for (int k = 0; k < 3; ++k) rig.tick();
  rig.servos.nodes[1].late_first = true;
  rig.tick();
  rig.tick();
  EXPECT_TRUE(rig.state.joint_valid[1]);
  EXPECT_NEAR(rig.state.joint_position[1], 0.1, 1e-6) << "the late frame's content is not used";
  EXPECT_EQ(rig.hal->jointCounters()[1].duplicates, 0);
  EXPECT_GE(rig.hal->jointCounters()[1].late, 1);
}

TEST(CanHal, DuplicateFeedbackIsCountedAndNotUsedTwice) {
  Rig rig;
  rig.up();
  rig.servos.nodes[0].duplicate = true;
  for (int k = 0; k < 5; ++k) rig.tick();
  EXPECT_GE(rig.hal->jointCounters()[0].duplicates, 3);
  EXPECT_EQ(rig.state.joint_status[0], JointStatus::LinkErrors);
  EXPECT_TRUE(rig.state.joint_valid[0]) << "the first copy is good data";
}

TEST(CanHal, BusOffLatchesForEveryJointOfThatBus) {
  Rig rig;
  rig.up();
  for (int k = 0; k < 3; ++k) rig.tick();
  ASSERT_EQ(rig.servos.device[1].sendErrorFrame(error_class::kBusOff), IoResult::Frame);
  rig.tick();
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::BusOff);
  EXPECT_EQ(rig.state.joint_status[0], JointStatus::Ok);
  EXPECT_TRUE(rig.hal->busCounters()[1].bus_off);
  ASSERT_EQ(rig.servos.device[1].sendErrorFrame(error_class::kRestarted), IoResult::Frame);
  for (int k = 0; k < 5; ++k) rig.tick();
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::BusOff) << "latched although the kernel restarted";
  EXPECT_EQ(rig.hal->busCounters()[1].restarts, 1);
}

TEST(CanHal, TheServosOwnStatesReachJointStatus) {
  Rig rig;
  rig.up();
  rig.tick();
  rig.servos.nodes[0].state = ServoState::TimeoutHold;
  rig.servos.nodes[0].fault_bits = fault_bit::kWatchdog;
  rig.servos.nodes[1].state = ServoState::Fault;
  rig.servos.nodes[1].fault_bits = fault_bit::kOverTemperature;
  rig.servos.nodes[2].state = ServoState::Off;
  rig.servos.nodes[0].freeze_echo = rig.servos.nodes[1].freeze_echo = rig.servos.nodes[2].freeze_echo = true;
  for (int k = 0; k < 4; ++k) rig.tick();
  EXPECT_EQ(rig.state.joint_status[0], JointStatus::ServoHold);
  EXPECT_EQ(rig.state.joint_status[1], JointStatus::ServoFault);
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::ServoOff);
  // In latched states the echo is frozen by design, but the samples are new.
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(rig.state.joint_valid[i]) << i;
  // Off that the host commanded is not a fault.
  rig.command.mode = ServoMode::Off;
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::Ok);
}

TEST(CanHal, FramesThatWouldLeaveLateAreDroppedNotDelayed) {
  Rig rig;
  rig.up();
  rig.tick();
  const int before0 = rig.servos.nodes[0].commands;
  const int before2 = rig.servos.nodes[2].commands;
  const int64_t dropped_before = rig.hal->busCounters()[1].tx_dropped;
  // 2 ms pass at every clock reading: the deadline (one period, 5 ms) falls within write().
  rig.clock.advance_per_call = 2'000'000;
  EXPECT_EQ(rig.hal->write(rig.command, rig.applied), HalStatus::Ok);
  rig.clock.advance_per_call = 0;
  rig.servos.pump();
  EXPECT_EQ(rig.servos.nodes[0].commands, before0 + 1) << "the first frames left in time";
  EXPECT_EQ(rig.servos.nodes[2].commands, before2) << "the last one would have been late";
  EXPECT_GT(rig.hal->busCounters()[1].tx_dropped, dropped_before);
  // The servo, rightly, still echoes the command before: the HAL's own drop is not the
  // link's fault and the sample is good.
  for (int k = 0; k < 3; ++k) rig.tick();
  EXPECT_EQ(rig.hal->jointCounters()[2].late, 0);
  EXPECT_TRUE(rig.state.joint_valid[2]);
  EXPECT_EQ(rig.state.joint_status[2], JointStatus::Ok);
}

TEST(CanHal, ActivationRefusesLatchedServosUntilAClear) {
  Rig rig;
  rig.up();
  rig.tick();
  ASSERT_EQ(rig.hal->deactivate(), HalStatus::Ok);  // the e-stop: the servos latch
  EXPECT_EQ(rig.hal->activate(), HalStatus::Error);
  EXPECT_NE(std::string(rig.hal->lastError()).find("configure() (a Clear) first"), std::string::npos)
      << rig.hal->lastError();
  for (const JointCounters& c : rig.hal->jointCounters()) EXPECT_EQ(c.duplicates + c.late, 0);
  ASSERT_EQ(rig.hal->configure(), HalStatus::Ok) << rig.hal->lastError();
  ASSERT_EQ(rig.hal->activate(), HalStatus::Ok) << rig.hal->lastError();
  rig.tick();
  rig.tick();
  EXPECT_TRUE(rig.state.joint_valid.all());
}

TEST(CanHal, NonFiniteCommandIsNeverSent) {
  Rig rig;
  rig.up();
  rig.tick();
  const int before = rig.servos.nodes[1].commands;
  rig.command.position[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(rig.hal->read(rig.state), HalStatus::Ok);
  EXPECT_EQ(rig.hal->write(rig.command, rig.applied), HalStatus::Error);
  rig.servos.pump();
  EXPECT_EQ(rig.servos.nodes[1].commands, before);
  EXPECT_EQ(rig.servos.nodes[0].commands, before + 1);
}

}  // namespace
}  // namespace softwalk::hal::can
