// The simulator's telemetry log: what is written reads back, byte-for-byte reproducibility,
// and a reader that refuses truncated, random, foreign and malicious files without
// crashing or allocating what a length field claims.
#include "softwalk/support_area.hpp"
#include "softwalk/telemetry/telemetry_csv.hpp"
#include "softwalk/telemetry/telemetry_log.hpp"
#include "softwalk/telemetry/telemetry_reader.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

using namespace softwalk;
using namespace softwalk::sim;
namespace fs = std::filesystem;

constexpr int kJoints = 5;
constexpr int kTicks = 6;
constexpr int64_t kStartNs = 3'000'000'000;  // the run does not start at t = 0
constexpr int64_t kPeriodNs = 5'000'000;

/// A fresh directory per test, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            (std::string("softwalk_tel_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

Eigen::Isometry3d pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TelemetryLogMetadata metadata() {
  TelemetryLogMetadata m;
  m.softwalk_version = "0.1.0";
  m.git_hash = "0123abcd";
  m.scenario_name = "unit_test";
  m.config_text = "name: unit_test\nduration_s: 1.0\n";
  m.seed = 42;
  m.control_period_s = 0.005;
  m.sole.half_length_m = 0.11;
  m.sole.half_width_m = 0.06;
  m.joint_names = {"R_HIP_Y", "R_HIP_R", "R_HIP_P", "R_KNEE_P", "R_ANKLE_P"};
  m.start_stamp_ns = kStartNs;
  return m;
}

/// One tick of synthetic telemetry, far from the origin with rotated feet; every value
/// depends on the tick so that a mixed-up tick or field shows.
struct Sample {
  hal::RobotState state;
  hal::JointCommand desired, applied;
  ControllerTelemetry tel;
  EstimatorOutput est;
  hal::SimGroundTruth truth;

  explicit Sample(int k) {
    const double t = 0.01 * k;
    state.resize(kJoints, 2);
    desired.resize(kJoints);
    applied.resize(kJoints);
    for (int j = 0; j < kJoints; ++j) {
      state.joint_position[j] = 0.1 * j + t;
      state.joint_velocity[j] = -0.2 * j - t;
      state.joint_torque[j] = 10.0 * j + 100 * t;
      state.joint_valid[j] = (j + k) % 3 != 0;
      desired.position[j] = 0.3 * j - t;
      applied.position[j] = 0.3 * j - t + 1e-3;  // the HAL clamps a little
      desired.velocity_ff[j] = 0.01 * j;
      applied.torque_ff[j] = -1.5 * j;
    }
    applied.mode = hal::ServoMode::DampedHold;
    state.force_torque[0].force_sensor = Eigen::Vector3d(1.0, 2.0, 180.0 + k);
    state.force_torque[0].valid = true;
    state.force_torque[1].torque_sensor = Eigen::Vector3d(-3.0, 0.5, 0.25 * k);
    state.imu.orientation_world_imu = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
    state.imu.valid = true;

    tel.tick = 1000 + k;
    tel.state = ControllerState::Walking;
    tel.stabilizer_active = true;
    tel.reference.phase = k < 3 ? StancePhase::DoubleSupport : StancePhase::LeftSupport;
    tel.reference.com_pos_world = Eigen::Vector3d(12.5 + t, -7.25, 0.78);
    tel.reference.zmp_world = Eigen::Vector2d(12.4 + t, -7.3);
    tel.reference.step_index = k / 2;
    tel.stabilizer.zmp_control_world = Eigen::Vector2d(12.45 + t, -7.31);
    tel.stabilizer.zmp_feasible_world = Eigen::Vector2d(12.44 + t, -7.29);
    tel.stabilizer.integral = Eigen::Vector2d(1e-4 * k, -2e-4 * k);
    tel.stabilizer.force_world = Eigen::Vector3d(3.0, -1.0, 372.0);
    tel.stabilizer.distribution_flags = 1u | 1024u;
    tel.stabilizer.feet[0].force_ref_world = Eigen::Vector3d(1.0, 0.0, 200.0 + k);
    tel.stabilizer.feet[1].force_ref_world = Eigen::Vector3d(2.0, 0.0, 172.0 - k);
    tel.stabilizer.feet[1].cop_ref_world = Eigen::Vector2d(12.3, -7.45);
    tel.stabilizer.feet[0].mu_ref_sole << 1, 2, 200 + k, 0.01, -0.02, 0.5;
    tel.stabilizer.feet[1].offset_sole << 1e-3, 2e-3, -3e-3, 0.01, 0.02, -0.03;
    tel.stabilizer.feet[1].stiffness_factor = 1.25;
    tel.stabilizer.feet[0].contact = SoleContactPhase::DoubleSupport;
    tel.ik.flags = 1u | 8u;
    tel.ik.iterations = 3 + k;
    tel.sole_target_world[1] = pose(12.2, -7.4, 0.01, -0.4);
    tel.steps_completed = k / 2;
    tel.tilt_deg = 1.5 + t;

    est.com_pos_world = Eigen::Vector3d(12.51 + t, -7.26, 0.779);
    est.zmp_world = Eigen::Vector3d(12.41 + t, -7.29, 0.0);
    est.zmp_valid = true;
    est.foot[0].sole_pose_world = pose(12.6, -7.15, 0.0, 0.6);   // left foot, yawed
    est.foot[1].sole_pose_world = pose(12.35, -7.42, 0.0, -0.4);  // right foot, yawed the other way
    est.foot[0].force_world = Eigen::Vector3d(0.5, -0.5, 199.0 + k);
    est.foot[1].cop_world = Eigen::Vector3d(12.31, -7.44, 0.0);
    est.foot[1].cop_valid = true;
    est.foot[0].contact = true;
    est.base_pose_world = pose(12.5, -7.3, 0.75, 0.1);

    // The support area as the controller computes it at the end of its tick.
    tel.support_world = supportPolygon(tel.reference.phase, est, metadata().sole);
    tel.support_box_world = supportBoundingBox(tel.reference.phase, est, metadata().sole);

    truth.stamp_ns = kStartNs + (k + 1) * kPeriodNs;
    truth.base_pose_world = pose(12.49, -7.31, 0.74, 0.12);
    truth.com_pos_world = Eigen::Vector3d(12.52 + t, -7.27, 0.781);
    truth.sole_pose_world[1] = pose(12.36, -7.41, 0.002, -0.41);
    truth.contact_force_world[0] = Eigen::Vector3d(0.0, 1.0, 201.0 + k);
    truth.contact_count[1] = 4;
    truth.pads_in_contact[0] = 9;
  }
};

/// Writes kTicks synthetic ticks; `duration_us` is what the wall clock would have said.
void writeLog(const std::string& path, const TelemetryLogOptions& options,
              double duration_us = 123.0) {
  TelemetryLog log;
  log.open(path, metadata(), options);
  for (int k = 0; k < kTicks; ++k) {
    const Sample s(k);
    ASSERT_TRUE(log.record(s.tel.tick, kStartNs + k * kPeriodNs, s.state, s.desired, s.applied, s.tel,
                           s.est, s.truth, duration_us + 5000.0 * k))
        << log.lastError();
  }
  ASSERT_TRUE(log.close());
  EXPECT_EQ(log.eventsWritten(), 1 + 7 * kTicks);
}

std::vector<uint8_t> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

struct RawEvent {
  std::string channel;
  int64_t timestamp;
  std::vector<uint8_t> data;
};

std::vector<RawEvent> rawEvents(const std::string& path) {
  lcm::LogFile f(path, "r");
  std::vector<RawEvent> events;
  while (const lcm::LogEvent* ev = f.readNextEvent()) {
    const auto* p = static_cast<const uint8_t*>(ev->data);
    events.push_back({ev->channel, ev->timestamp, std::vector<uint8_t>(p, p + ev->datalen)});
  }
  return events;
}

void writeRawEvents(const std::string& path, std::vector<RawEvent> events) {
  lcm::LogFile f(path, "w");
  ASSERT_TRUE(f.good());
  for (RawEvent& e : events) {
    lcm::LogEvent ev{};
    ev.timestamp = e.timestamp;
    ev.channel = e.channel;
    ev.datalen = static_cast<int32_t>(e.data.size());
    ev.data = e.data.data();
    ASSERT_EQ(f.writeEvent(&ev), 0);
  }
}

void putInt32(std::vector<uint8_t>& data, size_t offset, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) data[offset + static_cast<size_t>(i)] = static_cast<uint8_t>(u >> (24 - 8 * i));
}

/// Every event in order, with its channel and timestamp, and the decoded messages.
struct Collector final : TelemetryLogVisitor {
  std::vector<std::pair<std::string, int64_t>> order;
  std::vector<softwalk_lcm::log_metadata_t> metadata;
  std::vector<softwalk_lcm::robot_state_t> states;
  std::vector<softwalk_lcm::joint_command_t> desired, applied;
  std::vector<softwalk_lcm::stabilizer_t> stabilizer;
  std::vector<softwalk_lcm::controller_status_t> status;
  std::vector<softwalk_lcm::loop_timing_t> timing;
  std::vector<softwalk_lcm::sim_truth_t> truth;

  void onMetadata(int64_t ts, const softwalk_lcm::log_metadata_t& m) override {
    order.emplace_back(SOFTWALK_METADATA, ts);
    metadata.push_back(m);
  }
  void onRobotState(int64_t ts, const softwalk_lcm::robot_state_t& m) override {
    order.emplace_back(SOFTWALK_ROBOT_STATE, ts);
    states.push_back(m);
  }
  void onCommand(LogChannel c, int64_t ts, const softwalk_lcm::joint_command_t& m) override {
    const bool d = c == LogChannel::CommandDesired;
    order.emplace_back(d ? SOFTWALK_COMMAND_DESIRED : SOFTWALK_COMMAND_APPLIED, ts);
    (d ? desired : applied).push_back(m);
  }
  void onStabilizer(int64_t ts, const softwalk_lcm::stabilizer_t& m) override {
    order.emplace_back(SOFTWALK_STABILIZER, ts);
    stabilizer.push_back(m);
  }
  void onControllerStatus(int64_t ts, const softwalk_lcm::controller_status_t& m) override {
    order.emplace_back(SOFTWALK_CONTROLLER_STATUS, ts);
    status.push_back(m);
  }
  void onLoopTiming(int64_t ts, const softwalk_lcm::loop_timing_t& m) override {
    order.emplace_back(SOFTWALK_LOOP_TIMING, ts);
    timing.push_back(m);
  }
  void onSimTruth(int64_t ts, const softwalk_lcm::sim_truth_t& m) override {
    order.emplace_back(SOFTWALK_SIM_TRUTH, ts);
    truth.push_back(m);
  }
};

TEST(TelemetryLog, EveryChannelReadsBackWithSimulatedTimestamps) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  Collector c;
  const LogReadResult r = readTelemetryLog(path, c);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.events, 1 + 7 * kTicks);
  EXPECT_EQ(r.decoded, r.events);

  // Metadata first, then the seven channels per tick, all stamped with simulated time.
  ASSERT_EQ(c.order.size(), static_cast<size_t>(1 + 7 * kTicks));
  EXPECT_EQ(c.order[0].first, SOFTWALK_METADATA);
  EXPECT_EQ(c.order[0].second, kStartNs / 1000);
  for (int k = 0; k < kTicks; ++k) {
    for (int e = 0; e < 7; ++e) {
      const auto& ev = c.order[static_cast<size_t>(1 + 7 * k + e)];
      EXPECT_EQ(ev.first, logChannels()[static_cast<size_t>(e)].name);
      EXPECT_EQ(ev.second, (kStartNs + k * kPeriodNs) / 1000) << ev.first << " tick " << k;
    }
  }

  const softwalk_lcm::log_metadata_t& m = c.metadata.at(0);
  EXPECT_EQ(m.scenario_name, "unit_test");
  EXPECT_EQ(m.config_text, metadata().config_text);
  EXPECT_EQ(m.joint_names, metadata().joint_names);
  EXPECT_EQ(m.seed, 42);
  ASSERT_EQ(m.num_channels, kNumLogChannels);
  for (size_t i = 0; i < static_cast<size_t>(kNumLogChannels); ++i) {
    EXPECT_EQ(m.channels[i], logChannels()[i].name);
    EXPECT_EQ(m.type_hashes[i], logChannels()[i].type_hash);
  }
  EXPECT_EQ(findLogChannel(SOFTWALK_STABILIZER)->type_hash, softwalk_lcm::stabilizer_t::getHash());

  ASSERT_EQ(c.stabilizer.size(), static_cast<size_t>(kTicks));
  for (int k = 0; k < kTicks; ++k) {
    const Sample s(k);
    const auto ks = static_cast<size_t>(k);
    const auto& st = c.states[ks];
    EXPECT_EQ(st.utime, (kStartNs + k * kPeriodNs) / 1000);
    EXPECT_EQ(st.tick, 1000 + k);
    ASSERT_EQ(st.num_joints, kJoints);
    for (int j = 0; j < kJoints; ++j) {
      const auto js = static_cast<size_t>(j);
      EXPECT_EQ(st.joint_position[js], s.state.joint_position[j]);
      EXPECT_EQ(st.joint_torque[js], s.state.joint_torque[j]);
      EXPECT_EQ(st.joint_valid[js] != 0, s.state.joint_valid[j]);
      EXPECT_EQ(c.desired[ks].position[js], s.desired.position[j]);
      EXPECT_EQ(c.applied[ks].position[js], s.applied.position[j]);  // applied, not desired
      EXPECT_EQ(c.applied[ks].torque_ff[js], s.applied.torque_ff[j]);
    }
    EXPECT_EQ(c.applied[ks].mode, +softwalk_lcm::joint_command_t::MODE_DAMPED_HOLD);
    EXPECT_EQ(c.desired[ks].mode, +softwalk_lcm::joint_command_t::MODE_POSITION);
    EXPECT_EQ(st.ft_left_force[2], 180.0 + k);
    EXPECT_EQ(st.ft_right_torque[2], 0.25 * k);

    const auto& sb = c.stabilizer[ks];
    EXPECT_EQ(sb.zmp_control_world[0], s.tel.stabilizer.zmp_control_world.x());
    EXPECT_EQ(sb.zmp_ref_world[1], s.tel.reference.zmp_world.y());
    EXPECT_EQ(sb.zmp_measured_world[0], s.est.zmp_world.x());
    EXPECT_EQ(sb.com_ref_world[0], s.tel.reference.com_pos_world.x());
    EXPECT_EQ(sb.com_measured_world[0], s.est.com_pos_world.x());
    EXPECT_EQ(sb.force_ref_world[0][2], 200.0 + k);
    EXPECT_EQ(sb.force_ref_world[1][2], 172.0 - k);
    EXPECT_EQ(sb.force_measured_world[0][2], 199.0 + k);
    EXPECT_EQ(sb.cop_ref_world[1][1], -7.45);
    EXPECT_EQ(sb.wrench_ref_sole[0][softwalk_lcm::stabilizer_t::WRENCH_FORCE_Z], 200.0 + k);
    EXPECT_EQ(sb.offset_sole[1][softwalk_lcm::stabilizer_t::OFFSET_ROT_Z], -0.03);
    EXPECT_EQ(sb.stiffness_factor[1], 1.25);
    EXPECT_EQ(sb.contact_phase[0], +softwalk_lcm::stabilizer_t::SOLE_DOUBLE_SUPPORT);
    EXPECT_EQ(sb.distribution_flags, softwalk_lcm::stabilizer_t::DIST_ZMP_PROJECTED |
                                         softwalk_lcm::stabilizer_t::DIST_HELD_LAST_VALID);
    EXPECT_EQ(sb.phase, k < 3 ? +softwalk_lcm::stabilizer_t::PHASE_DOUBLE_SUPPORT
                              : +softwalk_lcm::stabilizer_t::PHASE_LEFT_SUPPORT);

    const auto& cs = c.status[ks];
    EXPECT_EQ(cs.state, +softwalk_lcm::controller_status_t::STATE_WALKING);
    EXPECT_EQ(cs.ik_iterations, 3 + k);
    EXPECT_EQ(cs.ik_flags, softwalk_lcm::controller_status_t::IK_CONVERGED |
                               softwalk_lcm::controller_status_t::IK_POSITION_LIMIT_ACTIVE);
    EXPECT_EQ(cs.steps_completed, k / 2);
    EXPECT_NEAR(cs.sole_target_orientation_wxyz[1][0], std::cos(-0.2), 1e-12);
    EXPECT_NEAR(cs.sole_target_orientation_wxyz[1][3], std::sin(-0.2), 1e-12);

    const auto& tr = c.truth[ks];
    EXPECT_EQ(tr.utime, s.truth.stamp_ns / 1000);  // after the physics step
    EXPECT_EQ(tr.com_position_world[0], s.truth.com_pos_world.x());
    EXPECT_EQ(tr.contact_force_world[0][2], 201.0 + k);
    EXPECT_EQ(tr.contact_count[1], 4);
    EXPECT_EQ(tr.pads_in_contact[0], 9);

    // Reproducible mode: no wall-clock value, whatever the caller measured.
    EXPECT_FALSE(c.timing[ks].duration_measured);
    EXPECT_EQ(c.timing[ks].tick_duration_us, 0.0);
    EXPECT_EQ(c.timing[ks].overruns, 0);
    EXPECT_EQ(c.timing[ks].period_us, 5000.0);
  }
}

TEST(TelemetryLog, SupportAreaBoundsTheRotatedSolesInContact) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  Collector c;
  ASSERT_TRUE(readTelemetryLog(path, c).ok());
  const TelemetryLogMetadata meta = metadata();
  for (int k = 0; k < kTicks; ++k) {
    const Sample s(k);
    const auto& sb = c.stabilizer[static_cast<size_t>(k)];
    // Corners of the sole rectangles the reference phase has on the ground, computed here
    // from the estimated sole poses: all inside the interval, each bound reached by one.
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (Side side : kSides) {
      if (!inContact(s.tel.reference.phase, side)) continue;
      const Eigen::Isometry3d& X = s.est[side].sole_pose_world;
      for (double sx : {-1.0, 1.0}) {
        for (double sy : {-1.0, 1.0}) {
          const Eigen::Vector3d corner =
              X * Eigen::Vector3d(sx * meta.sole.half_length_m, sy * meta.sole.half_width_m, 0.0);
          for (int a = 0; a < 2; ++a) {
            lo[a] = std::min(lo[a], corner[a]);
            hi[a] = std::max(hi[a], corner[a]);
          }
        }
      }
    }
    for (int a = 0; a < 2; ++a) {
      EXPECT_NEAR(sb.support_min_world[a], lo[a], 1e-12) << "tick " << k << " axis " << a;
      EXPECT_NEAR(sb.support_max_world[a], hi[a], 1e-12) << "tick " << k << " axis " << a;
    }
  }
}

TEST(TelemetryLog, IdenticalRunsGiveIdenticalBytes) {
  TempDir dir;
  // Different wall-clock durations: they must not reach a reproducible log.
  writeLog(dir.file("a.lcmlog"), {}, 100.0);
  writeLog(dir.file("b.lcmlog"), {}, 9000.0);
  const std::vector<uint8_t> a = bytesOf(dir.file("a.lcmlog"));
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == bytesOf(dir.file("b.lcmlog")));
}

TEST(TelemetryLog, TickDurationOnlyOnRequest) {
  TempDir dir;
  const std::string path = dir.file("timed.lcmlog");
  TelemetryLogOptions options;
  options.record_tick_duration = true;
  writeLog(path, options, 1000.0);  // durations 1000, 6000, 11000, ... us; period 5000 us
  Collector c;
  ASSERT_TRUE(readTelemetryLog(path, c).ok());
  ASSERT_EQ(c.timing.size(), static_cast<size_t>(kTicks));
  for (int k = 0; k < kTicks; ++k) {
    const auto& t = c.timing[static_cast<size_t>(k)];
    EXPECT_TRUE(t.duration_measured);
    EXPECT_EQ(t.tick_duration_us, 1000.0 + 5000.0 * k);
    EXPECT_EQ(t.max_tick_duration_us, 1000.0 + 5000.0 * k);
    EXPECT_EQ(t.overruns, k);  // every tick after the first exceeds the period
  }
}

TEST(TelemetryLog, RecordRefusesWrongSizesAndClosedLog) {
  TempDir dir;
  TelemetryLog log;
  Sample s(0);
  EXPECT_FALSE(log.record(0, 0, s.state, s.desired, s.applied, s.tel, s.est, s.truth, 0.0));
  EXPECT_NE(log.lastError().find("not open"), std::string::npos);
  log.open(dir.file("x.lcmlog"), metadata());
  s.applied.resize(kJoints + 1);
  EXPECT_FALSE(log.record(0, 0, s.state, s.desired, s.applied, s.tel, s.est, s.truth, 0.0));
  EXPECT_NE(log.lastError().find("size"), std::string::npos);

  TelemetryLogMetadata no_joints = metadata();
  no_joints.joint_names.clear();
  TelemetryLog other;
  EXPECT_THROW(other.open(dir.file("y.lcmlog"), no_joints), std::invalid_argument);
  EXPECT_THROW(other.open(dir.file("missing_dir/z.lcmlog"), metadata()), std::runtime_error);
}

TEST(TelemetryLogReader, RefusesMissingEmptyAndRandomFiles) {
  TempDir dir;
  Collector c;
  EXPECT_EQ(readTelemetryLog(dir.file("nope.lcmlog"), c).status, LogReadStatus::CannotOpen);
  writeBytes(dir.file("empty.lcmlog"), {});
  EXPECT_EQ(readTelemetryLog(dir.file("empty.lcmlog"), c).status, LogReadStatus::NotAnLcmLog);

  std::mt19937 rng(7);
  std::vector<uint8_t> random(64 * 1024);
  for (uint8_t& b : random) b = static_cast<uint8_t>(rng());
  writeBytes(dir.file("random.lcmlog"), random);
  LogReadResult r = readTelemetryLog(dir.file("random.lcmlog"), c);
  EXPECT_EQ(r.status, LogReadStatus::NotAnLcmLog);
  EXPECT_NE(r.message.find("not an LCM log"), std::string::npos) << r.message;

  // Random bytes behind a valid event marker: still refused, nothing decoded.
  random[0] = 0xED, random[1] = 0xA1, random[2] = 0xDA, random[3] = 0x01;
  writeBytes(dir.file("marker.lcmlog"), random);
  r = readTelemetryLog(dir.file("marker.lcmlog"), c);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.decoded, 0);
  EXPECT_TRUE(c.order.empty());
}

TEST(TelemetryLogReader, TruncatedFileIsReportedAndItsCompleteEventsKept) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  const std::vector<uint8_t> bytes = bytesOf(path);
  std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(bytes.size() * 2 / 3));
  writeBytes(dir.file("cut.lcmlog"), cut);
  Collector c;
  const LogReadResult r = readTelemetryLog(dir.file("cut.lcmlog"), c);
  EXPECT_EQ(r.status, LogReadStatus::Damaged);
  EXPECT_NE(r.message.find("truncated"), std::string::npos) << r.message;
  EXPECT_GT(r.decoded, 1);
  EXPECT_LT(r.decoded, 1 + 7 * kTicks);
  EXPECT_EQ(r.decoded, static_cast<int64_t>(c.order.size()));
}

TEST(TelemetryLogReader, ForeignLogsAreRefused) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  std::vector<RawEvent> events = rawEvents(path);
  ASSERT_EQ(events.size(), static_cast<size_t>(1 + 7 * kTicks));

  // Another program's log: its first event is not our metadata.
  std::vector<RawEvent> other{{"POSE", 10, {1, 2, 3, 4, 5, 6, 7, 8, 9}}, events[1]};
  writeRawEvents(dir.file("other.lcmlog"), other);
  Collector c;
  LogReadResult r = readTelemetryLog(dir.file("other.lcmlog"), c);
  EXPECT_EQ(r.status, LogReadStatus::NotSoftwalkLog);
  EXPECT_NE(r.message.find("POSE"), std::string::npos) << r.message;

  // An event on SOFTWALK_STABILIZER carrying a loop_timing_t: rejected by its fingerprint,
  // the rest of the log still read.
  std::vector<RawEvent> swapped = events;
  ASSERT_EQ(swapped[4].channel, SOFTWALK_STABILIZER);
  ASSERT_EQ(swapped[6].channel, SOFTWALK_LOOP_TIMING);
  swapped[4].data = swapped[6].data;
  writeRawEvents(dir.file("swapped.lcmlog"), swapped);
  Collector c2;
  r = readTelemetryLog(dir.file("swapped.lcmlog"), c2);
  EXPECT_EQ(r.status, LogReadStatus::Damaged);
  EXPECT_EQ(r.wrong_fingerprint, 1);
  EXPECT_EQ(r.decoded, 7 * kTicks);
  EXPECT_EQ(c2.stabilizer.size(), static_cast<size_t>(kTicks - 1));
  EXPECT_NE(r.message.find("fingerprint"), std::string::npos) << r.message;
}

TEST(TelemetryLogReader, MetadataOfAnotherTypeVersionIsRefused) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  std::vector<RawEvent> events = rawEvents(path);
  softwalk_lcm::log_metadata_t meta;
  ASSERT_EQ(meta.decode(events[0].data.data(), 0, static_cast<int>(events[0].data.size())),
            static_cast<int>(events[0].data.size()));
  meta.type_hashes[static_cast<size_t>(LogChannel::Stabilizer)] ^= 0x5a5a;
  events[0].data.assign(static_cast<size_t>(meta.getEncodedSize()), 0);
  meta.encode(events[0].data.data(), 0, static_cast<int>(events[0].data.size()));
  writeRawEvents(dir.file("v2.lcmlog"), events);
  Collector c;
  const LogReadResult r = readTelemetryLog(dir.file("v2.lcmlog"), c);
  EXPECT_EQ(r.status, LogReadStatus::NotSoftwalkLog);
  EXPECT_NE(r.message.find(SOFTWALK_STABILIZER), std::string::npos) << r.message;
  EXPECT_TRUE(c.order.empty());
}

TEST(TelemetryLogReader, NegativeAndHugeLengthsAreRejectedBeforeDecoding) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  std::vector<RawEvent> events = rawEvents(path);
  ASSERT_EQ(events[2].channel, SOFTWALK_COMMAND_DESIRED);
  ASSERT_EQ(events[1].channel, SOFTWALK_ROBOT_STATE);
  const size_t kNumJointsOffset = 8 + 8 + 8;  // fingerprint, utime, tick

  // Directly: a decoder given these would throw std::length_error or try to allocate
  // 2^31 * 8 bytes per array; the check refuses them from the length field alone.
  for (int32_t bad : {-1, -2147483647 - 1, 2147483647, kMaxLogJoints + 1, kJoints + 1}) {
    std::vector<uint8_t> cmd = events[2].data;
    putInt32(cmd, kNumJointsOffset, bad);
    const PayloadCheck check = checkPayload(LogChannel::CommandDesired, cmd.data(), static_cast<int64_t>(cmd.size()));
    EXPECT_TRUE(check == PayloadCheck::BadLength || check == PayloadCheck::SizeMismatch)
        << bad << ": " << toString(check);
  }
  EXPECT_EQ(checkPayload(LogChannel::CommandDesired, events[2].data.data(),
                         static_cast<int64_t>(events[2].data.size())),
            PayloadCheck::Ok);
  // A valid payload cut short, and one with a byte too many.
  EXPECT_NE(checkPayload(LogChannel::Stabilizer, events[4].data.data(),
                         static_cast<int64_t>(events[4].data.size()) - 1),
            PayloadCheck::Ok);
  std::vector<uint8_t> longer = events[4].data;
  longer.push_back(0);
  EXPECT_EQ(checkPayload(LogChannel::Stabilizer, longer.data(), static_cast<int64_t>(longer.size())),
            PayloadCheck::SizeMismatch);

  // Metadata strings: a zero, negative or huge string length.
  const std::vector<uint8_t>& meta = events[0].data;
  const size_t kFirstStringOffset = 8 + 8 + 8 + 4 + 4 + 4;  // ... num_joints, num_channels, version
  for (int32_t bad : {0, -5, 2147483647}) {
    std::vector<uint8_t> m = meta;
    putInt32(m, kFirstStringOffset, bad);
    EXPECT_EQ(checkPayload(LogChannel::Metadata, m.data(), static_cast<int64_t>(m.size())),
              PayloadCheck::BadLength)
        << bad;
  }
  std::vector<uint8_t> m = meta;
  putInt32(m, 8 + 8 + 8, -3);  // num_joints
  EXPECT_EQ(checkPayload(LogChannel::Metadata, m.data(), static_cast<int64_t>(m.size())), PayloadCheck::BadLength);

  // Through the reader: the bad events are skipped and counted, the others decoded.
  std::vector<RawEvent> bad = events;
  putInt32(bad[1].data, kNumJointsOffset, -1);
  putInt32(bad[2].data, kNumJointsOffset, 2147483647);
  putInt32(bad[9].data, kNumJointsOffset, 0);  // second tick's desired command: a size lie
  writeRawEvents(dir.file("bad.lcmlog"), bad);
  Collector c;
  const LogReadResult r = readTelemetryLog(dir.file("bad.lcmlog"), c);
  EXPECT_EQ(r.status, LogReadStatus::Damaged);
  EXPECT_EQ(r.bad_payload, 3);
  EXPECT_EQ(r.decoded, 1 + 7 * kTicks - 3);
  EXPECT_EQ(c.states.size(), static_cast<size_t>(kTicks - 1));
  EXPECT_EQ(c.desired.size(), static_cast<size_t>(kTicks - 2));

  // A metadata event with a lying string length makes the whole log unreadable.
  std::vector<RawEvent> bad_meta = events;
  putInt32(bad_meta[0].data, kFirstStringOffset, -5);
  writeRawEvents(dir.file("bad_meta.lcmlog"), bad_meta);
  Collector c2;
  EXPECT_EQ(readTelemetryLog(dir.file("bad_meta.lcmlog"), c2).status, LogReadStatus::NotSoftwalkLog);
  EXPECT_TRUE(c2.order.empty());
}

TEST(TelemetryLogReader, RandomCorruptionNeverCrashes) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  const std::vector<uint8_t> bytes = bytesOf(path);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> b = bytes;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int f = 0; f < flips; ++f) b[rng() % b.size()] = static_cast<uint8_t>(rng());
    writeBytes(dir.file("flip.lcmlog"), b);
    Collector c;
    const LogReadResult r = readTelemetryLog(dir.file("flip.lcmlog"), c);
    EXPECT_LE(r.decoded, r.events);
    if (!r.ok()) {
      EXPECT_FALSE(r.message.empty());
    }
  }
}

TEST(TelemetryLogCsv, OneFilePerChannelWithUnitsAndValues) {
  TempDir dir;
  const std::string path = dir.file("run.lcmlog");
  writeLog(path, {});
  const std::string csv = dir.file("csv");
  const LogReadResult r = exportTelemetryCsv(path, csv);
  ASSERT_TRUE(r.ok()) << r.message;
  for (const char* f : {"robot_state.csv", "command_desired.csv", "command_applied.csv", "stabilizer.csv",
                        "controller_status.csv", "loop_timing.csv", "sim_truth.csv", "metadata.txt"}) {
    EXPECT_TRUE(fs::exists(fs::path(csv) / f)) << f;
  }
  std::ifstream in(fs::path(csv) / "stabilizer.csv");
  std::string header;
  std::getline(in, header);
  std::vector<std::string> names;
  std::stringstream hs(header);
  for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  auto column = [&](const std::string& name) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return static_cast<int>(i);
    }
    ADD_FAILURE() << "no column " << name << " in " << header;
    return -1;
  };
  const int zmp_c = column("zmp_control_world.x[m]");
  const int fz_left = column("force_ref_world.left.z[N]");
  const int cop_y = column("wrench_ref_sole.left.cop_y[m]");
  const int ts = column("timestamp[us]");
  int rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');) cells.push_back(v);
    ASSERT_EQ(cells.size(), names.size());
    const Sample s(rows);
    EXPECT_NEAR(std::stod(cells[static_cast<size_t>(zmp_c)]), s.tel.stabilizer.zmp_control_world.x(), 1e-8);
    EXPECT_NEAR(std::stod(cells[static_cast<size_t>(fz_left)]), 200.0 + rows, 1e-8);
    EXPECT_NEAR(std::stod(cells[static_cast<size_t>(cop_y)]), -0.02, 1e-12);
    EXPECT_EQ(std::stoll(cells[static_cast<size_t>(ts)]), (kStartNs + rows * kPeriodNs) / 1000);
  }
  EXPECT_EQ(rows, kTicks);

  std::ifstream rs(fs::path(csv) / "robot_state.csv");
  std::getline(rs, header);
  EXPECT_NE(header.find("position.R_KNEE_P[rad]"), std::string::npos) << header;
  EXPECT_NE(header.find("torque.R_HIP_Y[Nm]"), std::string::npos);

  // A damaged log: reported, the valid events still exported.
  const std::vector<uint8_t> bytes = bytesOf(path);
  writeBytes(dir.file("cut.lcmlog"), std::vector<uint8_t>(bytes.begin(), bytes.end() - 10));
  EXPECT_EQ(exportTelemetryCsv(dir.file("cut.lcmlog"), dir.file("csv2")).status, LogReadStatus::Damaged);
  EXPECT_TRUE(fs::exists(fs::path(dir.file("csv2")) / "stabilizer.csv"));
}

}  // namespace

