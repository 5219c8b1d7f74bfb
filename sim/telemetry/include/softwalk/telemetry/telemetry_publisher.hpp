// Live telemetry over LCM: the control tick hands a fixed-size snapshot to a lock-free
// single-producer/single-consumer ring; a publisher thread encodes it into the same
// messages as the log (telemetry_messages.hpp: same channels, types and field values) and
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
// The publisher is written in this header (telemetry_publisher.cpp only checks that it
// stands on its own): push() is inlined into the control loop that calls it.
#pragma once

#include "softwalk/telemetry/telemetry_messages.hpp"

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

/// Multicast on the LCM default group with TTL 0: the packets never leave the host.
inline constexpr const char* kDefaultTelemetryUrl = "udpm://239.255.76.67:7667?ttl=0";

static_assert(std::atomic<uint64_t>::is_always_lock_free,
              "the telemetry ring needs lock-free 64-bit atomics");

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
  std::vector<uint8_t> buffer_;
  softwalk_lcm::log_metadata_t metadata_;
  TelemetryMessages messages_;
};

// =======================================================================================
// Implementation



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
  max_tick_duration_us_ = 0.0;
  overruns_ = 0;
  for (auto* counter : {&queued_, &dropped_, &decimated_, &invalid_, &publish_errors_}) counter->store(0);
  for (auto& counter : published_) counter.store(0);

  messages_.resize(n);
  // The same metadata message as the log's first event.
  metadata_ = metadataMessage(metadata);
  buffer_.assign(static_cast<size_t>(std::max(messages_.largestEncodedSize(), metadata_.getEncodedSize())), 0);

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
    fillRobotState(messages_.robot_state, utime, s);
    publishMessage(LogChannel::RobotState, messages_.robot_state);
  }
  if (due(LogChannel::CommandDesired)) {
    fillCommand(messages_.desired, utime, s.tick, s.desired);
    publishMessage(LogChannel::CommandDesired, messages_.desired);
  }
  if (due(LogChannel::CommandApplied)) {
    fillCommand(messages_.applied, utime, s.tick, s.applied);
    publishMessage(LogChannel::CommandApplied, messages_.applied);
  }
  if (due(LogChannel::Stabilizer)) {
    fillStabilizer(messages_.stabilizer, utime, s);
    publishMessage(LogChannel::Stabilizer, messages_.stabilizer);
  }
  if (due(LogChannel::ControllerStatus)) {
    fillStatus(messages_.status, utime, s);
    publishMessage(LogChannel::ControllerStatus, messages_.status);
  }
  if (due(LogChannel::LoopTiming)) {
    fillTiming(messages_.timing, utime, s, period_us_, options_.record_tick_duration);
    publishMessage(LogChannel::LoopTiming, messages_.timing);
  }
  if (due(LogChannel::SimTruth)) {
    fillTruth(messages_.truth, s);
    publishMessage(LogChannel::SimTruth, messages_.truth);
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
