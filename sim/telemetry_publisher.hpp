// Live telemetry over LCM: the control tick hands a fixed-size snapshot to a lock-free
// single-producer/single-consumer ring; a publisher thread encodes it into the same
// messages as the log (sim/telemetry_log.hpp: same channels, types and field values) and
// publishes them with lcm::LCM on a configurable URL.
//
// Real-time side (push): copies the tick's record into a slot preallocated at start(), no
// allocation, no lock, no system call, no I/O. When the ring is full the NEWEST record is
// dropped and counted: the tick never waits for the network.
// Publisher side (thread, or drain() when started without a thread): pops, fills the
// messages, encodes and publishes; allocation and blocking are allowed there.
//
// Decimation: channel c is published on ticks with tick % decimation[c] == 0 (1: every
// tick, 0: never). A tick due on no channel is not even copied. For SOFTWALK_METADATA the
// decimation is a repeat period: the metadata is published once at start and then on
// every tick that is a multiple of it, so that a viewer started late learns the joint
// names and the configuration.
//
// This file is header-only on purpose: test and benchmark binaries that do not link
// softwalk_telemetry can use the real-time side; telemetry_publisher.cpp only checks that
// the header stands on its own.
#pragma once

#include "telemetry_log.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace softwalk::sim {

/// Largest joint count a snapshot holds (HRP-4 has 34 actuated joints).
inline constexpr int kMaxSnapshotJoints = 64;
/// Multicast on the LCM default group with TTL 0: the packets never leave the host.
inline constexpr const char* kDefaultTelemetryUrl = "udpm://239.255.76.67:7667?ttl=0";

/// One tick's record, fixed size (no heap member): what TelemetryLog::record() takes, with
/// the joint vectors in arrays of kMaxSnapshotJoints. Copying it never allocates.
struct TelemetrySnapshot {
  struct Command {
    hal::ServoMode mode = hal::ServoMode::Position;
    std::array<double, kMaxSnapshotJoints> position{};     ///< [rad]
    std::array<double, kMaxSnapshotJoints> velocity_ff{};  ///< [rad/s]
    std::array<double, kMaxSnapshotJoints> torque_ff{};    ///< [Nm]
  };

  int64_t tick = 0;
  int64_t stamp_ns = 0;        ///< HAL clock of the tick [ns]
  uint32_t channel_mask = 0;   ///< bit LogChannel: the channels due this tick
  int32_t num_joints = 0;
  std::array<double, kMaxSnapshotJoints> joint_position{};  ///< [rad]
  std::array<double, kMaxSnapshotJoints> joint_velocity{};  ///< [rad/s]
  std::array<double, kMaxSnapshotJoints> joint_torque{};    ///< [Nm]
  std::array<bool, kMaxSnapshotJoints> joint_valid{};
  std::array<hal::ForceTorqueSample, 2> force_torque{};     ///< left, right (absent: invalid zeros)
  hal::ImuSample imu;
  Command desired;
  Command applied;
  ControllerTelemetry telemetry;
  EstimatorOutput estimate;
  hal::SimGroundTruth truth;
  double tick_duration_us = 0.0;      ///< wall clock of Controller::update() (0 if not recorded)
  double max_tick_duration_us = 0.0;  ///< since start(), over every pushed tick
  int64_t overruns = 0;               ///< ticks since start() longer than the period
};

// Copying a snapshot into a ring slot must never touch the heap: no member may own memory.
static_assert(std::is_trivially_destructible_v<TelemetrySnapshot>,
              "TelemetrySnapshot must hold no heap-owning member (the tick copies it)");
static_assert(std::atomic<uint64_t>::is_always_lock_free,
              "the telemetry ring needs lock-free 64-bit atomics");
static_assert(kNumLogChannels <= 32, "TelemetrySnapshot::channel_mask has 32 bits");

/// Single-producer/single-consumer ring of preallocated slots. The producer writes into
/// the slot it gets from beginPush() and publishes it with commitPush(); the consumer
/// reads front() and releases it with pop(). Head and tail are free-running counters
/// (no wrap-around ambiguity); the slot of counter i is i & (capacity - 1).
template <class T>
class SpscRing {
 public:
  /// Allocates `capacity` slots (a power of two >= 2). Not thread-safe: call it before
  /// the threads start. Throws std::invalid_argument otherwise.
  void reset(size_t capacity) {
    if (capacity < 2 || (capacity & (capacity - 1)) != 0) {
      throw std::invalid_argument("telemetry ring capacity must be a power of two >= 2, got " +
                                  std::to_string(capacity));
    }
    slots_ = std::make_unique<T[]>(capacity);
    mask_ = capacity - 1;
    head_.store(0, std::memory_order_relaxed);
    tail_.store(0, std::memory_order_relaxed);
  }
  size_t capacity() const { return mask_ + 1; }

  /// Producer: the free slot to fill, or nullptr when the ring is full.
  T* beginPush() {
    const uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) > mask_) return nullptr;
    return &slots_[tail & mask_];
  }
  /// Producer: makes the slot of the last beginPush() visible to the consumer.
  void commitPush() { tail_.store(tail_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Consumer: the oldest filled slot, or nullptr when empty.
  const T* front() const {
    const uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[head & mask_];
  }
  /// Consumer: frees the slot of front().
  void pop() { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Filled slots (exact from either side's point of view only for that side's own counter).
  size_t size() const {
    return static_cast<size_t>(tail_.load(std::memory_order_acquire) - head_.load(std::memory_order_acquire));
  }

 private:
  std::unique_ptr<T[]> slots_;
  size_t mask_ = 0;
  // Apart on their own cache lines: the producer writes tail_, the consumer head_.
  alignas(64) std::atomic<uint64_t> head_{0};
  alignas(64) std::atomic<uint64_t> tail_{0};
};

struct TelemetryPublisherOptions {
  std::string lcm_url = kDefaultTelemetryUrl;
  /// Ring slots (power of two). At 200 Hz, 256 slots hold 1.3 s of ticks.
  size_t ring_capacity = 256;
  /// Per LogChannel: publish on ticks with tick % n == 0 (1 every tick, 0 never). For
  /// Metadata: repeat period in ticks (0: only once, at start). CanStatus is written to
  /// the log only (softwalk-sim --hal can); the live publisher does not carry it.
  std::array<int, kNumLogChannels> decimation{1, 1, 1, 1, 1, 1, 1, 200, 0};
  /// Put the wall-clock tick duration into loop_timing_t (a live view wants it; a log
  /// written for reproducibility does not, see TelemetryLogOptions).
  bool record_tick_duration = true;
  /// false: no thread; the owner calls drain() (deterministic tests, single-threaded tools).
  bool start_thread = true;
  /// How long the publisher thread sleeps when the ring is empty [us].
  int idle_sleep_us = 500;
};

/// What happened to one push().
enum class PushResult {
  Queued = 0,   ///< copied into the ring
  Decimated,    ///< no channel due this tick: nothing copied
  Dropped,      ///< ring full: this record was dropped and counted
  Invalid,      ///< a joint vector does not have the size given at start(), or not started
};

class TelemetryPublisher {
 public:
  TelemetryPublisher() = default;
  ~TelemetryPublisher() { stop(); }
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  /// Opens lcm::LCM on options.lcm_url, sizes the ring and every message, queues the
  /// metadata and (start_thread) starts the publisher thread. Throws std::invalid_argument
  /// (no joints or more than kMaxSnapshotJoints, bad period, ring capacity or decimation)
  /// or std::runtime_error (the LCM URL cannot be opened), each naming the problem.
  void start(const TelemetryLogMetadata& metadata, const TelemetryPublisherOptions& options = {});

  /// Real-time: copies one tick into the ring (same arguments as TelemetryLog::record()).
  /// Never allocates, locks, blocks or throws.
  PushResult push(int64_t tick, int64_t stamp_ns, const hal::RobotState& state,
                  const hal::JointCommand& desired, const hal::JointCommand& applied,
                  const ControllerTelemetry& telemetry, const EstimatorOutput& estimate,
                  const hal::SimGroundTruth& truth, double tick_duration_us) noexcept;

  /// Without a thread: publishes everything queued (metadata first after start()).
  /// Returns the number of records popped. With a thread running it does nothing.
  int drain();

  /// Publishes what is queued, then stops the thread. The LCM instance stays open (memq://
  /// subscribers can still handle what was published) until start() or destruction.
  void stop();

  bool running() const { return started_; }
  /// The LCM instance messages are published on (tests subscribe on it with memq://).
  /// Only after start().
  lcm::LCM& lcm() { return *lcm_; }

  // Counters: safe to read from any thread.
  int64_t queued() const { return queued_.load(std::memory_order_relaxed); }
  int64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  int64_t decimated() const { return decimated_.load(std::memory_order_relaxed); }
  int64_t invalid() const { return invalid_.load(std::memory_order_relaxed); }
  int64_t published(LogChannel c) const {
    return published_[static_cast<size_t>(c)].load(std::memory_order_relaxed);
  }
  int64_t publishErrors() const { return publish_errors_.load(std::memory_order_relaxed); }
  size_t ringCapacity() const { return ring_.capacity(); }

 private:
  void run();
  void publishRecord(const TelemetrySnapshot& s);
  void publishMetadata(int64_t utime, int64_t tick);
  template <class Msg>
  void publishMessage(LogChannel c, const Msg& msg);

  TelemetryPublisherOptions options_;
  std::unique_ptr<lcm::LCM> lcm_;
  SpscRing<TelemetrySnapshot> ring_;
  std::thread thread_;
  std::atomic<bool> stop_requested_{false};
  bool started_ = false;
  bool metadata_pending_ = false;

  // Producer-only state.
  int num_joints_ = 0;
  double period_us_ = 0.0;
  double max_tick_duration_us_ = 0.0;
  int64_t overruns_ = 0;

  // Counters.
  std::atomic<int64_t> queued_{0};
  std::atomic<int64_t> dropped_{0};
  std::atomic<int64_t> decimated_{0};
  std::atomic<int64_t> invalid_{0};
  std::atomic<int64_t> publish_errors_{0};
  std::array<std::atomic<int64_t>, kNumLogChannels> published_{};

  // Consumer-only state: the messages, sized at start(), and the encoding buffer.
  SoleGeometry sole_;
  std::vector<uint8_t> buffer_;
  softwalk_lcm::log_metadata_t metadata_;
  softwalk_lcm::robot_state_t robot_state_;
  softwalk_lcm::joint_command_t desired_;
  softwalk_lcm::joint_command_t applied_;
  softwalk_lcm::stabilizer_t stabilizer_;
  softwalk_lcm::controller_status_t status_;
  softwalk_lcm::loop_timing_t timing_;
  softwalk_lcm::sim_truth_t truth_;
};

// =======================================================================================
// Implementation

namespace telemetry_detail {

inline uint32_t bit(LogChannel c) { return 1u << static_cast<unsigned>(c); }

inline void copy3(double (&dst)[3], const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) dst[i] = v[i];
}
inline void copy2(double (&dst)[2], const Eigen::Vector2d& v) {
  dst[0] = v.x();
  dst[1] = v.y();
}
inline void copy6(double (&dst)[6], const Eigen::Matrix<double, 6, 1>& v) {
  for (int i = 0; i < 6; ++i) dst[i] = v[i];
}
/// (w, x, y, z) with w >= 0: one sign for the same rotation, as the log writes it.
inline void copyQuat(double (&dst)[4], const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  dst[0] = q.w();
  dst[1] = q.x();
  dst[2] = q.y();
  dst[3] = q.z();
}

inline void copyJoints(std::array<double, kMaxSnapshotJoints>& dst, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) dst[static_cast<size_t>(i)] = v[i];
}

inline void copyCommand(TelemetrySnapshot::Command& dst, const hal::JointCommand& cmd) {
  dst.mode = cmd.mode;
  copyJoints(dst.position, cmd.position);
  copyJoints(dst.velocity_ff, cmd.velocity_ff);
  copyJoints(dst.torque_ff, cmd.torque_ff);
}

/// Copies one tick's inputs into a snapshot (no allocation): the one conversion shared by
/// the live publisher and the log writer, so that both give the same messages.
inline void captureSnapshot(TelemetrySnapshot& s, int num_joints, int64_t tick, int64_t stamp_ns,
                            const hal::RobotState& state, const hal::JointCommand& desired,
                            const hal::JointCommand& applied, const ControllerTelemetry& telemetry,
                            const EstimatorOutput& estimate, const hal::SimGroundTruth& truth) {
  s.tick = tick;
  s.stamp_ns = stamp_ns;
  s.num_joints = num_joints;
  copyJoints(s.joint_position, state.joint_position);
  copyJoints(s.joint_velocity, state.joint_velocity);
  copyJoints(s.joint_torque, state.joint_torque);
  for (Eigen::Index i = 0; i < state.joint_valid.size(); ++i) {
    s.joint_valid[static_cast<size_t>(i)] = state.joint_valid[i];
  }
  for (size_t i = 0; i < 2; ++i) {
    s.force_torque[i] = i < state.force_torque.size() ? state.force_torque[i] : hal::ForceTorqueSample{};
  }
  s.imu = state.imu;
  copyCommand(s.desired, desired);
  copyCommand(s.applied, applied);
  s.telemetry = telemetry;
  s.estimate = estimate;
  s.truth = truth;
}

inline void fillCommand(softwalk_lcm::joint_command_t& m, int64_t utime, int64_t tick,
                        const TelemetrySnapshot::Command& c) {
  m.utime = utime;
  m.tick = tick;
  m.mode = static_cast<int8_t>(c.mode);
  for (size_t i = 0; i < m.position.size(); ++i) {
    m.position[i] = c.position[i];
    m.velocity_ff[i] = c.velocity_ff[i];
    m.torque_ff[i] = c.torque_ff[i];
  }
}

inline void fillRobotState(softwalk_lcm::robot_state_t& m, int64_t utime, const TelemetrySnapshot& s) {
  m.utime = utime;
  m.tick = s.tick;
  for (size_t i = 0; i < m.joint_position.size(); ++i) {
    m.joint_position[i] = s.joint_position[i];
    m.joint_velocity[i] = s.joint_velocity[i];
    m.joint_torque[i] = s.joint_torque[i];
    m.joint_valid[i] = s.joint_valid[i];
  }
  const hal::ForceTorqueSample& left = s.force_torque[0];
  const hal::ForceTorqueSample& right = s.force_torque[1];
  copy3(m.ft_left_force, left.force_sensor);
  copy3(m.ft_left_torque, left.torque_sensor);
  m.ft_left_valid = left.valid;
  copy3(m.ft_right_force, right.force_sensor);
  copy3(m.ft_right_torque, right.torque_sensor);
  m.ft_right_valid = right.valid;
  const Eigen::Quaterniond& q = s.imu.orientation_world_imu;
  m.imu_orientation_wxyz[0] = q.w();
  m.imu_orientation_wxyz[1] = q.x();
  m.imu_orientation_wxyz[2] = q.y();
  m.imu_orientation_wxyz[3] = q.z();
  copy3(m.imu_angular_velocity, s.imu.angular_velocity_imu);
  copy3(m.imu_linear_acceleration, s.imu.linear_acceleration_imu);
  m.imu_valid = s.imu.valid;
}

inline void fillStabilizer(softwalk_lcm::stabilizer_t& m, int64_t utime, const TelemetrySnapshot& s,
                           const SoleGeometry& sole) {
  const ControllerTelemetry& tel = s.telemetry;
  const EstimatorOutput& est = s.estimate;
  const StabilizerTelemetry& st = tel.stabilizer;
  m.utime = utime;
  m.tick = s.tick;
  m.active = tel.stabilizer_active;
  m.phase = static_cast<int8_t>(tel.reference.phase);
  // Support area: bounding interval of the rectangles of the soles the reference has on
  // the ground, at their estimated poses (as in the log).
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (Side side : kSides) {
    if (!inContact(tel.reference.phase, side)) continue;
    const Eigen::Isometry3d& X = est[side].sole_pose_world;
    const double yaw = std::atan2(X.linear()(1, 0), X.linear()(0, 0));
    const double c = std::abs(std::cos(yaw)), sn = std::abs(std::sin(yaw));
    const double half[2] = {c * sole.half_length_m + sn * sole.half_width_m,
                            sn * sole.half_length_m + c * sole.half_width_m};
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], X.translation()[a] - half[a]);
      hi[a] = std::max(hi[a], X.translation()[a] + half[a]);
    }
  }
  for (int a = 0; a < 2; ++a) {
    const bool any = lo[a] <= hi[a];
    m.support_min_world[a] = any ? lo[a] : std::numeric_limits<double>::quiet_NaN();
    m.support_max_world[a] = any ? hi[a] : std::numeric_limits<double>::quiet_NaN();
  }
  copy3(m.com_ref_world, tel.reference.com_pos_world);
  copy3(m.com_vel_ref_world, tel.reference.com_vel_world);
  copy3(m.com_measured_world, est.com_pos_world);
  copy3(m.com_vel_measured_world, est.com_vel_world);
  copy2(m.zmp_ref_world, tel.reference.zmp_world);
  copy2(m.zmp_measured_world, est.zmp_world.head<2>());
  m.zmp_measured_valid = est.zmp_valid;
  m.ground_height_world = est.ground_height_world;
  copy2(m.com_error, st.com_error);
  copy2(m.integral, st.integral);
  copy2(m.zmp_control_world, st.zmp_control_world);
  m.zmp_com_status = static_cast<int8_t>(st.zmp_com_status);
  copy2(m.zmp_feasible_world, st.zmp_feasible_world);
  copy3(m.net_force_ref_world, st.force_world);
  copy3(m.net_force_measured_world, est.net_force_world);
  m.distribution_flags = static_cast<int32_t>(st.distribution_flags);
  for (int i = 0; i < 2; ++i) {
    const StabilizerFootTelemetry& f = st.feet[static_cast<size_t>(i)];
    const FootEstimate& e = est.foot[static_cast<size_t>(i)];
    m.contact_phase[i] = static_cast<int8_t>(f.contact);
    m.contact_detected[i] = e.contact;
    copy3(m.force_ref_world[i], f.force_ref_world);
    copy3(m.force_measured_world[i], e.force_world);
    copy2(m.cop_ref_world[i], f.cop_ref_world);
    copy3(m.cop_measured_world[i], e.cop_world);
    m.cop_measured_valid[i] = e.cop_valid;
    m.weight_ratio[i] = f.weight_ratio;
    copy6(m.wrench_ref_sole[i], f.mu_ref_sole);
    copy6(m.wrench_measured_sole[i], f.mu_meas_sole);
    m.stiffness_factor[i] = f.stiffness_factor;
    copy6(m.offset_sole[i], f.offset_sole);
    copy6(m.offset_rate_sole[i], f.rate_sole);
    m.offset_limited[i] = f.offset_limited;
    m.rate_limited[i] = f.rate_limited;
    m.admittance_status[i] = static_cast<int8_t>(f.status);
  }
}

inline void fillStatus(softwalk_lcm::controller_status_t& m, int64_t utime, const TelemetrySnapshot& s) {
  const ControllerTelemetry& tel = s.telemetry;
  const EstimatorOutput& est = s.estimate;
  m.utime = utime;
  m.tick = s.tick;
  m.state = static_cast<int8_t>(tel.state);
  m.safety_event = static_cast<int8_t>(tel.safety_event);
  m.tilt_deg = tel.tilt_deg;
  m.com_support_distance_m = tel.com_support_distance_m;
  m.steps_completed = tel.steps_completed;
  m.walk_finished = tel.walk_finished;
  m.step_index = tel.reference.step_index;
  m.pending_steps = tel.reference.pending_steps;
  m.reference_time_s = tel.reference.time_s;
  m.swinging = tel.reference.swinging;
  m.swing_side = static_cast<int8_t>(index(tel.reference.swing_side));
  m.swing_progress = tel.reference.swing_progress;
  m.ik_flags = static_cast<int32_t>(tel.ik.flags);
  m.ik_iterations = tel.ik.iterations;
  m.ik_factorizations = tel.ik.factorizations;
  for (int i = 0; i < 2; ++i) {
    const auto si = static_cast<size_t>(i);
    m.ik_sole_position_error_m[i] = tel.ik.sole_position_error_m[si];
    m.ik_sole_orientation_error_rad[i] = tel.ik.sole_orientation_error_rad[si];
    copy3(m.sole_target_position_world[i], tel.sole_target_world[si].translation());
    copyQuat(m.sole_target_orientation_wxyz[i], tel.sole_target_world[si].linear());
    m.ft_valid[i] = est.foot[si].ft_valid;
    m.anchor[i] = est.foot[si].anchor;
  }
  m.ik_com_error_m = tel.ik.com_error_m;
  m.ik_torso_orientation_error_rad = tel.ik.torso_orientation_error_rad;
  m.ik_pelvis_orientation_error_rad = tel.ik.pelvis_orientation_error_rad;
  m.ik_posture_error_rms_rad = tel.ik.posture_error_rms_rad;
  m.ik_cost = tel.ik.cost;
  m.has_estimate = est.has_estimate;
  m.kinematics_valid = est.kinematics_valid;
  m.imu_valid = est.imu_valid;
  m.zmp_valid = est.zmp_valid;
  m.contact_mismatch = est.contact_mismatch;
  m.anchor_fallback = est.anchor_fallback;
  copy3(m.base_position_world, est.base_pose_world.translation());
  copyQuat(m.base_orientation_wxyz, est.base_pose_world.linear());
}

inline void fillTiming(softwalk_lcm::loop_timing_t& m, int64_t utime, const TelemetrySnapshot& s,
                       double period_us, bool measured) {
  m.utime = utime;
  m.tick = s.tick;
  m.period_us = period_us;
  m.duration_measured = measured;
  m.tick_duration_us = measured ? s.tick_duration_us : 0.0;
  m.max_tick_duration_us = s.max_tick_duration_us;
  m.overruns = s.overruns;
}

inline void fillTruth(softwalk_lcm::sim_truth_t& m, const TelemetrySnapshot& s) {
  const hal::SimGroundTruth& truth = s.truth;
  m.utime = truth.stamp_ns / 1000;
  m.tick = s.tick;
  copy3(m.base_position_world, truth.base_pose_world.translation());
  copyQuat(m.base_orientation_wxyz, truth.base_pose_world.linear());
  copy3(m.base_linear_velocity_world, truth.base_linear_velocity_world);
  copy3(m.base_angular_velocity_world, truth.base_angular_velocity_world);
  copy3(m.com_position_world, truth.com_pos_world);
  copy3(m.com_velocity_world, truth.com_vel_world);
  for (int i = 0; i < 2; ++i) {
    const auto si = static_cast<size_t>(i);
    copy3(m.sole_position_world[i], truth.sole_pose_world[si].translation());
    copyQuat(m.sole_orientation_wxyz[i], truth.sole_pose_world[si].linear());
    copy3(m.contact_force_world[i], truth.contact_force_world[si]);
    m.contact_count[i] = truth.contact_count[si];
    m.sole_mean_compression_m[i] = truth.sole_mean_compression_m[si];
    m.sole_max_compression_m[i] = truth.sole_max_compression_m[si];
    m.pads_in_contact[i] = truth.pads_in_contact[si];
  }
}

}  // namespace telemetry_detail

inline void TelemetryPublisher::start(const TelemetryLogMetadata& metadata,
                                      const TelemetryPublisherOptions& options) {
  stop();
  const int n = static_cast<int>(metadata.joint_names.size());
  if (n == 0 || n > kMaxSnapshotJoints) {
    throw std::invalid_argument("telemetry publisher: " + std::to_string(n) + " joint names (need 1 to " +
                                std::to_string(kMaxSnapshotJoints) + ")");
  }
  if (!(metadata.control_period_s > 0.0) || !std::isfinite(metadata.control_period_s)) {
    throw std::invalid_argument("telemetry publisher: control_period_s must be > 0");
  }
  for (size_t c = 0; c < options.decimation.size(); ++c) {
    if (options.decimation[c] < 0) {
      throw std::invalid_argument(std::string("telemetry publisher: negative decimation for ") +
                                  logChannels()[c].name);
    }
  }
  if (options.idle_sleep_us <= 0) throw std::invalid_argument("telemetry publisher: idle_sleep_us must be > 0");
  ring_.reset(options.ring_capacity);  // throws on a bad capacity

  auto lcm = std::make_unique<lcm::LCM>(options.lcm_url);
  if (!lcm->good()) {
    throw std::runtime_error("telemetry publisher: cannot open LCM URL '" + options.lcm_url +
                             "' (for udpm:// the host needs a multicast route, see docs/telemetry.md)");
  }
  lcm_ = std::move(lcm);
  options_ = options;
  num_joints_ = n;
  period_us_ = metadata.control_period_s * 1e6;
  sole_ = metadata.sole;
  max_tick_duration_us_ = 0.0;
  overruns_ = 0;
  for (auto* counter : {&queued_, &dropped_, &decimated_, &invalid_, &publish_errors_}) counter->store(0);
  for (auto& counter : published_) counter.store(0);

  const auto un = static_cast<size_t>(n);
  robot_state_ = {};
  robot_state_.num_joints = n;
  robot_state_.joint_position.assign(un, 0.0);
  robot_state_.joint_velocity.assign(un, 0.0);
  robot_state_.joint_torque.assign(un, 0.0);
  robot_state_.joint_valid.assign(un, 0);
  for (auto* cmd : {&desired_, &applied_}) {
    *cmd = {};
    cmd->num_joints = n;
    cmd->position.assign(un, 0.0);
    cmd->velocity_ff.assign(un, 0.0);
    cmd->torque_ff.assign(un, 0.0);
  }
  stabilizer_ = {};
  status_ = {};
  timing_ = {};
  truth_ = {};

  // The same metadata message as the log's first event.
  metadata_ = {};
  metadata_.utime = metadata.start_stamp_ns / 1000;
  metadata_.format_version = softwalk_lcm::log_metadata_t::LOG_FORMAT_VERSION;
  metadata_.softwalk_version = metadata.softwalk_version;
  metadata_.git_hash = metadata.git_hash;
  metadata_.scenario_name = metadata.scenario_name;
  metadata_.seed = metadata.seed;
  metadata_.simulated = metadata.simulated;
  metadata_.control_period_s = metadata.control_period_s;
  metadata_.sole_half_length_m = metadata.sole.half_length_m;
  metadata_.sole_half_width_m = metadata.sole.half_width_m;
  metadata_.config_text = metadata.config_text;
  metadata_.num_joints = n;
  metadata_.joint_names = metadata.joint_names;
  for (const LogChannelInfo& c : logChannels()) {
    metadata_.channels.push_back(c.name);
    metadata_.type_names.push_back(c.type_name);
    metadata_.type_hashes.push_back(c.type_hash);
  }
  metadata_.num_channels = static_cast<int32_t>(metadata_.channels.size());

  const int largest = std::max({robot_state_.getEncodedSize(), desired_.getEncodedSize(),
                                stabilizer_.getEncodedSize(), status_.getEncodedSize(),
                                timing_.getEncodedSize(), truth_.getEncodedSize(),
                                metadata_.getEncodedSize()});
  buffer_.assign(static_cast<size_t>(largest), 0);

  metadata_pending_ = true;
  stop_requested_.store(false);
  started_ = true;
  if (options_.start_thread) thread_ = std::thread([this] { run(); });
}

inline PushResult TelemetryPublisher::push(int64_t tick, int64_t stamp_ns, const hal::RobotState& state,
                                           const hal::JointCommand& desired,
                                           const hal::JointCommand& applied,
                                           const ControllerTelemetry& telemetry,
                                           const EstimatorOutput& estimate,
                                           const hal::SimGroundTruth& truth,
                                           double tick_duration_us) noexcept {
  using namespace telemetry_detail;
  const Eigen::Index n = num_joints_;
  if (!started_ || state.joint_position.size() != n || state.joint_velocity.size() != n ||
      state.joint_torque.size() != n || state.joint_valid.size() != n ||
      desired.position.size() != n || desired.velocity_ff.size() != n ||
      desired.torque_ff.size() != n || applied.position.size() != n ||
      applied.velocity_ff.size() != n || applied.torque_ff.size() != n) {
    invalid_.fetch_add(1, std::memory_order_relaxed);
    return PushResult::Invalid;
  }
  // Timing statistics cover every tick, published or not.
  if (options_.record_tick_duration && std::isfinite(tick_duration_us)) {
    max_tick_duration_us_ = std::max(max_tick_duration_us_, tick_duration_us);
    if (tick_duration_us > period_us_) ++overruns_;
  }

  uint32_t mask = 0;
  for (int c = 0; c < kNumLogChannels; ++c) {
    if (c == static_cast<int>(LogChannel::CanStatus)) continue;  // not captured here (log only)
    const int every = options_.decimation[static_cast<size_t>(c)];
    if (every > 0 && tick % every == 0) mask |= 1u << static_cast<unsigned>(c);
  }
  if (mask == 0) {
    decimated_.fetch_add(1, std::memory_order_relaxed);
    return PushResult::Decimated;
  }
  TelemetrySnapshot* s = ring_.beginPush();
  if (s == nullptr) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return PushResult::Dropped;
  }
  captureSnapshot(*s, num_joints_, tick, stamp_ns, state, desired, applied, telemetry, estimate, truth);
  s->channel_mask = mask;
  const bool measured = options_.record_tick_duration && std::isfinite(tick_duration_us);
  s->tick_duration_us = measured ? tick_duration_us : 0.0;
  s->max_tick_duration_us = max_tick_duration_us_;
  s->overruns = overruns_;
  ring_.commitPush();
  queued_.fetch_add(1, std::memory_order_relaxed);
  return PushResult::Queued;
}

template <class Msg>
void TelemetryPublisher::publishMessage(LogChannel c, const Msg& msg) {
  const int size = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
  const LogChannelInfo& info = logChannels()[static_cast<size_t>(c)];
  if (size < 0 || lcm_->publish(info.name, buffer_.data(), static_cast<unsigned>(size)) != 0) {
    publish_errors_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  published_[static_cast<size_t>(c)].fetch_add(1, std::memory_order_relaxed);
}

inline void TelemetryPublisher::publishMetadata(int64_t utime, int64_t tick) {
  metadata_.utime = utime;
  metadata_.tick = tick;
  publishMessage(LogChannel::Metadata, metadata_);
}

inline void TelemetryPublisher::publishRecord(const TelemetrySnapshot& s) {
  using namespace telemetry_detail;
  const int64_t utime = s.stamp_ns / 1000;
  auto due = [&](LogChannel c) { return (s.channel_mask & bit(c)) != 0; };
  if (due(LogChannel::Metadata)) publishMetadata(utime, s.tick);
  if (due(LogChannel::RobotState)) {
    fillRobotState(robot_state_, utime, s);
    publishMessage(LogChannel::RobotState, robot_state_);
  }
  if (due(LogChannel::CommandDesired)) {
    fillCommand(desired_, utime, s.tick, s.desired);
    publishMessage(LogChannel::CommandDesired, desired_);
  }
  if (due(LogChannel::CommandApplied)) {
    fillCommand(applied_, utime, s.tick, s.applied);
    publishMessage(LogChannel::CommandApplied, applied_);
  }
  if (due(LogChannel::Stabilizer)) {
    fillStabilizer(stabilizer_, utime, s, sole_);
    publishMessage(LogChannel::Stabilizer, stabilizer_);
  }
  if (due(LogChannel::ControllerStatus)) {
    fillStatus(status_, utime, s);
    publishMessage(LogChannel::ControllerStatus, status_);
  }
  if (due(LogChannel::LoopTiming)) {
    fillTiming(timing_, utime, s, period_us_, options_.record_tick_duration);
    publishMessage(LogChannel::LoopTiming, timing_);
  }
  if (due(LogChannel::SimTruth)) {
    fillTruth(truth_, s);
    publishMessage(LogChannel::SimTruth, truth_);
  }
}

inline int TelemetryPublisher::drain() {
  if (!started_ || thread_.joinable()) return 0;
  if (metadata_pending_) {
    metadata_pending_ = false;
    publishMetadata(metadata_.utime, 0);
  }
  int popped = 0;
  while (const TelemetrySnapshot* s = ring_.front()) {
    publishRecord(*s);
    ring_.pop();
    ++popped;
  }
  return popped;
}

inline void TelemetryPublisher::run() {
  if (metadata_pending_) {
    metadata_pending_ = false;
    publishMetadata(metadata_.utime, 0);
  }
  for (;;) {
    // Read the flag before looking at the ring: whatever was pushed before stop() is
    // then published before the thread ends.
    const bool stopping = stop_requested_.load(std::memory_order_acquire);
    bool any = false;
    while (const TelemetrySnapshot* s = ring_.front()) {
      publishRecord(*s);
      ring_.pop();
      any = true;
    }
    if (stopping) return;
    if (!any) std::this_thread::sleep_for(std::chrono::microseconds(options_.idle_sleep_us));
  }
}

inline void TelemetryPublisher::stop() {
  if (!started_) return;
  stop_requested_.store(true, std::memory_order_release);
  if (thread_.joinable()) {
    thread_.join();
  } else {
    drain();
  }
  started_ = false;  // lcm_ stays open until the next start(): memq subscribers still read it
}

}  // namespace softwalk::sim
