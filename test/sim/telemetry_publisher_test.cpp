// The live telemetry publisher over memq:// (never multicast): it publishes the same bytes
// the log writes, honours per-channel decimation, publishes from its thread everything
// pushed before stop(), and drops-and-counts instead of blocking when its ring is full.
#include "softwalk/telemetry/telemetry_log.hpp"
#include "softwalk/telemetry/telemetry_publisher.hpp"
#include "softwalk/telemetry/telemetry_reader.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

using namespace softwalk;
using namespace softwalk::sim;
namespace fs = std::filesystem;

constexpr int kJoints = 7;
constexpr int64_t kStartNs = 41'000'000'000;  // not at t = 0
constexpr int64_t kPeriodNs = 5'000'000;
constexpr int64_t kFirstTick = 8000;

TelemetryLogMetadata metadata() {
  TelemetryLogMetadata m;
  m.softwalk_version = "0.1.0";
  m.git_hash = "feedbeef";
  m.scenario_name = "publisher_test";
  m.config_text = "name: publisher_test\n";
  m.seed = 7;
  m.control_period_s = 0.005;
  m.sole.half_length_m = 0.11;
  m.sole.half_width_m = 0.065;
  m.joint_names = {"R_HIP_Y", "R_HIP_R", "R_HIP_P", "R_KNEE_P", "R_ANKLE_P", "R_ANKLE_R", "CHEST_Y"};
  m.start_stamp_ns = kStartNs;
  return m;
}

Eigen::Isometry3d pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

/// One tick, far from the origin with yawed feet; every value depends on k so that a
/// mixed-up tick, joint or field shows.
struct Sample {
  int64_t tick;
  int64_t stamp_ns;
  hal::RobotState state;
  hal::JointCommand desired, applied;
  ControllerTelemetry tel;
  EstimatorOutput est;
  hal::SimGroundTruth truth;
  double duration_us;

  explicit Sample(int k, int num_ft = 2) {
    const double t = 0.01 * k;
    tick = kFirstTick + k;
    stamp_ns = kStartNs + k * kPeriodNs;
    state.resize(kJoints, num_ft);
    state.stamp_ns = stamp_ns;
    desired.resize(kJoints);
    applied.resize(kJoints);
    for (int j = 0; j < kJoints; ++j) {
      state.joint_position[j] = 0.1 * j + t;
      state.joint_velocity[j] = -0.2 * j - t;
      state.joint_torque[j] = 10.0 * j + 100 * t;
      state.joint_valid[j] = (j + k) % 3 != 0;
      desired.position[j] = 0.3 * j - t;
      applied.position[j] = 0.3 * j - t + 1e-3;
      desired.velocity_ff[j] = 0.01 * j + t;
      applied.torque_ff[j] = -1.5 * j;
    }
    applied.mode = hal::ServoMode::DampedHold;
    if (num_ft > 1) {
      state.force_torque[0].force_sensor = Eigen::Vector3d(1.0, 2.0, 180.0 + k);
      state.force_torque[0].valid = true;
      state.force_torque[1].torque_sensor = Eigen::Vector3d(-3.0, 0.5, 0.25 * k);
    }
    state.imu.orientation_world_imu =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.7 + t, Eigen::Vector3d(1, 2, 3).normalized()));
    state.imu.angular_velocity_imu = Eigen::Vector3d(0.1, -0.2, t);
    state.imu.valid = true;

    tel.tick = tick;
    tel.state = ControllerState::Walking;
    tel.stabilizer_active = true;
    tel.reference.phase = k % 4 < 2 ? StancePhase::DoubleSupport : StancePhase::RightSupport;
    tel.reference.com_pos_world = Eigen::Vector3d(-31.5 + t, 17.25, 0.78);
    tel.reference.zmp_world = Eigen::Vector2d(-31.4 + t, 17.3);
    tel.reference.step_index = k / 3;
    tel.stabilizer.zmp_control_world = Eigen::Vector2d(-31.45 + t, 17.31);
    tel.stabilizer.force_world = Eigen::Vector3d(3.0, -1.0, 372.0 + k);
    tel.stabilizer.feet[1].force_ref_world = Eigen::Vector3d(2.0, 0.0, 172.0 - k);
    tel.stabilizer.feet[0].offset_sole << 1e-3, 2e-3, -3e-3 * k, 0.01, 0.02, -0.03;
    tel.stabilizer.feet[1].stiffness_factor = 1.25 + t;
    tel.sole_target_world[0] = pose(-31.3, 17.4, 0.01, 2.9);  // yaw near pi: quaternion sign
    tel.ik.iterations = 3 + k;
    tel.tilt_deg = 1.5 + t;

    est.com_pos_world = Eigen::Vector3d(-31.49 + t, 17.26, 0.779);
    est.zmp_world = Eigen::Vector3d(-31.41 + t, 17.29, 0.0);
    est.zmp_valid = true;
    est.foot[0].sole_pose_world = pose(-31.2, 17.4, 0.0, 0.6);
    est.foot[1].sole_pose_world = pose(-31.45, 17.1, 0.0, -0.4);
    est.foot[0].force_world = Eigen::Vector3d(0.5, -0.5, 199.0 + k);
    est.base_pose_world = pose(-31.5, 17.3, 0.75, 0.1 + t);

    truth.stamp_ns = stamp_ns + kPeriodNs;
    truth.base_pose_world = pose(-31.49, 17.31, 0.74, 0.12);
    truth.com_pos_world = Eigen::Vector3d(-31.48 + t, 17.27, 0.781);
    truth.contact_force_world[1] = Eigen::Vector3d(0.0, 1.0, 201.0 + k);
    truth.pads_in_contact[0] = 9 + k % 5;

    duration_us = 900.0 + 2500.0 * (k % 4);  // some ticks overrun the 5 ms period
  }

  PushResult pushTo(TelemetryPublisher& p) const {
    return p.push(tick, stamp_ns, state, desired, applied, tel, est, truth, duration_us);
  }
};

struct Received {
  std::string channel;
  std::vector<uint8_t> data;
};

/// Collects every message published on the publisher's (memq) LCM instance. Subscribed with
/// a static function, as everything here subscribes: GCC 12's -fsanitize=vptr breaks LCM's
/// member-function subscription (its callback receives user data 0x1; docs/reliability.md).
class Collector {
 public:
  explicit Collector(lcm::LCM& lcm) : lcm_(lcm) { lcm.subscribeFunction(".*", &Collector::onMessage, this); }
  /// Dispatches everything the memq queue holds.
  void handleAll() {
    while (lcm_.handleTimeout(0) > 0) {
    }
  }
  const std::vector<Received>& messages() const { return messages_; }
  std::vector<const Received*> on(const char* channel) const {
    std::vector<const Received*> out;
    for (const Received& r : messages_) {
      if (r.channel == channel) out.push_back(&r);
    }
    return out;
  }

 private:
  static void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Collector* self) {
    const auto* p = static_cast<const uint8_t*>(rbuf->data);
    self->messages_.push_back({channel, std::vector<uint8_t>(p, p + rbuf->data_size)});
  }
  lcm::LCM& lcm_;
  std::vector<Received> messages_;
};

template <class Msg>
Msg decode(const Received& r) {
  Msg m;
  EXPECT_EQ(m.decode(r.data.data(), 0, static_cast<int>(r.data.size())), static_cast<int>(r.data.size()));
  return m;
}

TelemetryPublisherOptions memqOptions() {
  TelemetryPublisherOptions o;
  o.lcm_url = "memq://";
  o.start_thread = false;
  o.decimation.fill(1);
  o.decimation[static_cast<size_t>(LogChannel::Metadata)] = 0;  // only at start
  return o;
}

// Live and logged telemetry must be interchangeable: a viewer or tool that reads one reads
// the other. Same inputs, same bytes, channel by channel, in the log's event order.
TEST(TelemetryPublisher, PublishesTheBytesTheLogWrites) {
  constexpr int kTicks = 9;
  const fs::path path = fs::temp_directory_path() / ("softwalk_pub_" + std::to_string(::getpid()) + ".lcmlog");
  {
    TelemetryLog log;
    TelemetryLogOptions lo;
    lo.record_tick_duration = true;
    log.open(path.string(), metadata(), lo);
    for (int k = 0; k < kTicks; ++k) {
      const Sample s(k);
      ASSERT_TRUE(log.record(s.tick, s.stamp_ns, s.state, s.desired, s.applied, s.tel, s.est, s.truth,
                             s.duration_us));
    }
    ASSERT_TRUE(log.close());
  }
  std::vector<Received> logged;
  {
    lcm::LogFile f(path.string(), "r");
    while (const lcm::LogEvent* ev = f.readNextEvent()) {
      const auto* p = static_cast<const uint8_t*>(ev->data);
      logged.push_back({ev->channel, std::vector<uint8_t>(p, p + ev->datalen)});
    }
  }
  fs::remove(path);

  TelemetryPublisher pub;
  pub.start(metadata(), memqOptions());
  Collector rx(pub.lcm());
  for (int k = 0; k < kTicks; ++k) EXPECT_EQ(Sample(k).pushTo(pub), PushResult::Queued);
  EXPECT_EQ(pub.drain(), kTicks);
  rx.handleAll();

  ASSERT_EQ(logged.size(), 1u + 7u * kTicks);
  ASSERT_EQ(rx.messages().size(), logged.size());
  for (size_t i = 0; i < logged.size(); ++i) {
    EXPECT_EQ(rx.messages()[i].channel, logged[i].channel) << "message " << i;
    EXPECT_TRUE(rx.messages()[i].data == logged[i].data) << "message " << i << " on " << logged[i].channel;
  }
  EXPECT_EQ(pub.queued(), kTicks);
  EXPECT_EQ(pub.dropped(), 0);
  EXPECT_EQ(pub.publishErrors(), 0);
  for (const LogChannelInfo& c : logChannels()) {
    // The CAN status is the CAN HAL's and goes to the log only (softwalk-sim --hal can).
    const int64_t expected = c.channel == LogChannel::Metadata ? 1 : (c.channel == LogChannel::CanStatus ? 0 : kTicks);
    EXPECT_EQ(pub.published(c.channel), expected) << c.name;
  }
}

// Each channel on the ticks that are multiples of its decimation, with that tick's content;
// ticks due on no channel are not queued at all; the metadata repeats with its period.
TEST(TelemetryPublisher, DecimatesPerChannel) {
  TelemetryPublisherOptions o = memqOptions();
  const std::map<LogChannel, int> every = {
      {LogChannel::RobotState, 4},       {LogChannel::CommandDesired, 8}, {LogChannel::CommandApplied, 0},
      {LogChannel::Stabilizer, 5},       {LogChannel::ControllerStatus, 20},
      {LogChannel::LoopTiming, 10},      {LogChannel::SimTruth, 0},       {LogChannel::Metadata, 25}};
  for (const auto& [c, n] : every) o.decimation[static_cast<size_t>(c)] = n;
  constexpr int kTicks = 103;
  TelemetryPublisher pub;
  pub.start(metadata(), o);
  Collector rx(pub.lcm());
  int expected_queued = 0;
  for (int k = 0; k < kTicks; ++k) {
    const Sample s(k);
    bool due = false;
    for (const auto& [c, n] : every) due = due || (n > 0 && s.tick % n == 0);
    expected_queued += due ? 1 : 0;
    EXPECT_EQ(s.pushTo(pub), due ? PushResult::Queued : PushResult::Decimated) << "tick " << s.tick;
  }
  pub.drain();
  rx.handleAll();
  EXPECT_EQ(pub.queued(), expected_queued);
  EXPECT_EQ(pub.decimated(), kTicks - expected_queued);
  EXPECT_LT(expected_queued, kTicks);

  for (const auto& [c, n] : every) {
    const LogChannelInfo& info = logChannels()[static_cast<size_t>(c)];
    const auto got = rx.on(info.name);
    int64_t expected = 0;
    for (int k = 0; k < kTicks; ++k) expected += (n > 0 && (kFirstTick + k) % n == 0) ? 1 : 0;
    if (c == LogChannel::Metadata) ++expected;  // once at start
    EXPECT_EQ(static_cast<int64_t>(got.size()), expected) << info.name;
    EXPECT_EQ(pub.published(c), expected) << info.name;
    // Every message passes the log reader's validation for its channel.
    for (const Received* r : got) {
      EXPECT_EQ(checkPayload(c, r->data.data(), static_cast<int64_t>(r->data.size())), PayloadCheck::Ok)
          << info.name;
    }
  }

  // Content: each decimated robot state is the one of its own tick.
  for (const Received* r : rx.on(SOFTWALK_ROBOT_STATE)) {
    const auto m = decode<softwalk_lcm::robot_state_t>(*r);
    ASSERT_EQ(m.tick % 4, 0);
    const Sample s(static_cast<int>(m.tick - kFirstTick));
    EXPECT_EQ(m.utime, s.stamp_ns / 1000);
    ASSERT_EQ(m.num_joints, kJoints);
    for (int j = 0; j < kJoints; ++j) {
      EXPECT_EQ(m.joint_position[static_cast<size_t>(j)], s.state.joint_position[j]);
      EXPECT_EQ(m.joint_valid[static_cast<size_t>(j)] != 0, s.state.joint_valid[j]);
    }
    EXPECT_EQ(m.ft_left_force[2], s.state.force_torque[0].force_sensor.z());
  }
  // Loop timing: the overrun count covers every tick pushed, not only the published ones.
  const auto timing = rx.on(SOFTWALK_LOOP_TIMING);
  ASSERT_FALSE(timing.empty());
  const auto last = decode<softwalk_lcm::loop_timing_t>(*timing.back());
  int64_t overruns = 0;
  for (int64_t k = 0; k <= last.tick - kFirstTick; ++k) overruns += Sample(static_cast<int>(k)).duration_us > 5000.0;
  EXPECT_EQ(last.overruns, overruns);
  EXPECT_TRUE(last.duration_measured);
  EXPECT_DOUBLE_EQ(last.max_tick_duration_us, 900.0 + 2500.0 * 3);
  // Repeated metadata carries the tick it was sent with, so a late viewer can place it.
  const auto meta = rx.on(SOFTWALK_METADATA);
  ASSERT_GE(meta.size(), 2u);
  const auto m1 = decode<softwalk_lcm::log_metadata_t>(*meta[1]);
  EXPECT_EQ(m1.tick % 25, 0);
  EXPECT_GE(m1.tick, kFirstTick);
  EXPECT_EQ(m1.joint_names, metadata().joint_names);
}

// The real use: a thread publishes while the tick pushes; stop() publishes what is queued.
TEST(TelemetryPublisher, ThreadPublishesEverythingQueued) {
  TelemetryPublisherOptions o = memqOptions();
  o.start_thread = true;
  o.ring_capacity = 1024;
  constexpr int kTicks = 500;
  TelemetryPublisher pub;
  pub.start(metadata(), o);
  Collector rx(pub.lcm());
  for (int k = 0; k < kTicks; ++k) {
    ASSERT_EQ(Sample(k).pushTo(pub), PushResult::Queued);
    if (k % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  pub.stop();
  rx.handleAll();
  EXPECT_EQ(pub.dropped(), 0);
  const auto states = rx.on(SOFTWALK_STABILIZER);
  ASSERT_EQ(states.size(), static_cast<size_t>(kTicks));
  for (int k = 0; k < kTicks; ++k) {  // in order, each with its own tick's content
    const auto m = decode<softwalk_lcm::stabilizer_t>(*states[static_cast<size_t>(k)]);
    const Sample s(k);
    EXPECT_EQ(m.tick, s.tick);
    EXPECT_EQ(m.net_force_ref_world[2], s.tel.stabilizer.force_world.z());
    EXPECT_EQ(m.com_ref_world[0], s.tel.reference.com_pos_world.x());
  }
  // The metadata goes out once, from start(); the thread may publish it before the
  // collector subscribes, so count it at the publisher.
  EXPECT_EQ(pub.published(LogChannel::Metadata), 1);
  EXPECT_LE(rx.on(SOFTWALK_METADATA).size(), 1u);
}

// A stalled publisher must never hold the tick: a full ring drops the newest record and
// counts it; what was queued is still published, and pushing works again once drained.
TEST(TelemetryPublisher, FullRingDropsNewestAndCounts) {
  TelemetryPublisherOptions o = memqOptions();
  o.ring_capacity = 8;
  TelemetryPublisher pub;
  pub.start(metadata(), o);  // no thread: nothing drains until drain()
  Collector rx(pub.lcm());
  double slowest_push_us = 0.0;
  for (int k = 0; k < 30; ++k) {
    const Sample s(k);
    const auto t0 = std::chrono::steady_clock::now();
    const PushResult r = s.pushTo(pub);
    const auto t1 = std::chrono::steady_clock::now();
    slowest_push_us = std::max(slowest_push_us, std::chrono::duration<double, std::micro>(t1 - t0).count());
    EXPECT_EQ(r, k < 8 ? PushResult::Queued : PushResult::Dropped) << k;
  }
  EXPECT_EQ(pub.dropped(), 22);
  EXPECT_EQ(pub.queued(), 8);
  EXPECT_LT(slowest_push_us, 10000.0);  // returned at once, not after a wait
  EXPECT_EQ(pub.drain(), 8);
  rx.handleAll();
  const auto states = rx.on(SOFTWALK_ROBOT_STATE);
  ASSERT_EQ(states.size(), 8u);
  EXPECT_EQ(decode<softwalk_lcm::robot_state_t>(*states.front()).tick, kFirstTick);
  EXPECT_EQ(decode<softwalk_lcm::robot_state_t>(*states.back()).tick, kFirstTick + 7);  // the oldest kept
  EXPECT_EQ(Sample(40).pushTo(pub), PushResult::Queued);
  EXPECT_EQ(pub.drain(), 1);
}

// A robot without F/T sensors (or fewer than two) publishes them as invalid zeros, as the log.
TEST(TelemetryPublisher, MissingForceSensorsAreInvalidZeros) {
  TelemetryPublisher pub;
  pub.start(metadata(), memqOptions());
  Collector rx(pub.lcm());
  ASSERT_EQ(Sample(3, 0).pushTo(pub), PushResult::Queued);
  pub.drain();
  rx.handleAll();
  const auto states = rx.on(SOFTWALK_ROBOT_STATE);
  ASSERT_EQ(states.size(), 1u);
  const auto m = decode<softwalk_lcm::robot_state_t>(*states[0]);
  EXPECT_FALSE(m.ft_left_valid);
  EXPECT_FALSE(m.ft_right_valid);
  EXPECT_EQ(m.ft_left_force[2], 0.0);
}

TEST(TelemetryPublisher, WrongJointCountIsRefusedAndCounted) {
  TelemetryPublisher pub;
  Sample s(1);
  EXPECT_EQ(s.pushTo(pub), PushResult::Invalid);  // not started
  pub.start(metadata(), memqOptions());
  s.applied.resize(kJoints - 1);
  EXPECT_EQ(s.pushTo(pub), PushResult::Invalid);
  EXPECT_EQ(pub.invalid(), 1);
  EXPECT_EQ(pub.queued(), 0);
}

TEST(TelemetryPublisher, StartValidatesItsInputs) {
  TelemetryPublisher pub;
  TelemetryPublisherOptions o = memqOptions();
  o.ring_capacity = 100;
  EXPECT_THROW(pub.start(metadata(), o), std::invalid_argument);
  o = memqOptions();
  o.decimation[2] = -1;
  EXPECT_THROW(pub.start(metadata(), o), std::invalid_argument);
  TelemetryLogMetadata m = metadata();
  m.joint_names.assign(kMaxSnapshotJoints + 1, "J");
  EXPECT_THROW(pub.start(m, memqOptions()), std::invalid_argument);
  m.joint_names.clear();
  EXPECT_THROW(pub.start(m, memqOptions()), std::invalid_argument);
  o = memqOptions();
  o.lcm_url = "nosuchprovider://x";
  try {
    pub.start(metadata(), o);
    ADD_FAILURE() << "an unknown LCM provider was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchprovider://x"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(pub.running());
}

}  // namespace

