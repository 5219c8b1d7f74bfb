// The telemetry hand-off the control tick pays: TelemetryPublisher::push() of an HRP-4-sized
// record (34 joints) into the publisher's ring (softwalk-sim --lcm-url). Goal: under 1 us.

#include "softwalk/telemetry/telemetry_publisher.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

namespace {

using namespace softwalk;

constexpr int kJoints = 34;

struct HandoffInputs {
  hal::RobotState state;
  hal::JointCommand desired, applied;
  ControllerTelemetry tel;
  EstimatorOutput est;
  hal::SimGroundTruth truth;

  HandoffInputs() {
    state.resize(kJoints, 2);
    desired.resize(kJoints);
    applied.resize(kJoints);
    for (int j = 0; j < kJoints; ++j) {
      state.joint_position[j] = 0.01 * j;
      desired.position[j] = -0.01 * j;
    }
    tel.reference.com_pos_world = Eigen::Vector3d(100.0, -40.0, 0.78);
  }
};

sim::TelemetryLogMetadata handoffMetadata() {
  sim::TelemetryLogMetadata meta;
  meta.control_period_s = 0.005;
  for (int j = 0; j < kJoints; ++j) meta.joint_names.push_back("J" + std::to_string(j));
  return meta;
}

sim::TelemetryPublisherOptions handoffOptions() {
  sim::TelemetryPublisherOptions options;
  options.lcm_url = "memq://";
  options.start_thread = false;  // drained by the benchmark, outside the timing
  options.ring_capacity = 256;
  options.decimation.fill(1);    // every channel due: decimation only makes push cheaper
  return options;
}

/// What the tick pays at a control rate: the copy into a ring that is not full. The ring
/// is drained every 256 pushes with the timer paused (the publisher thread's work).
void BM_TelemetryHandoff(benchmark::State& st) {
  sim::TelemetryPublisher publisher;
  publisher.start(handoffMetadata(), handoffOptions());
  HandoffInputs in;
  int64_t tick = 0;
  for (auto _ : st) {
    in.state.joint_position[0] = 1e-6 * static_cast<double>(tick);
    const sim::PushResult r = publisher.push(tick, tick * 5'000'000, in.state, in.desired, in.applied,
                                             in.tel, in.est, in.truth, 250.0);
    benchmark::DoNotOptimize(r);
    if ((++tick & 255) == 0) {
      st.PauseTiming();
      publisher.drain();
      st.ResumeTiming();
    }
  }
  st.counters["dropped"] = static_cast<double>(publisher.dropped());
}
BENCHMARK(BM_TelemetryHandoff);

/// When the publisher cannot keep up: every push finds the ring full, drops and counts.
void BM_TelemetryHandoffFullRing(benchmark::State& st) {
  sim::TelemetryPublisher publisher;
  publisher.start(handoffMetadata(), handoffOptions());
  HandoffInputs in;
  int64_t tick = 0;
  for (size_t i = 0; i < publisher.ringCapacity(); ++i, ++tick) {
    publisher.push(tick, 0, in.state, in.desired, in.applied, in.tel, in.est, in.truth, 250.0);
  }
  for (auto _ : st) {
    const sim::PushResult r = publisher.push(tick, tick * 5'000'000, in.state, in.desired, in.applied,
                                             in.tel, in.est, in.truth, 250.0);
    benchmark::DoNotOptimize(r);
    ++tick;
  }
  st.counters["queued"] = static_cast<double>(publisher.queued());
}
BENCHMARK(BM_TelemetryHandoffFullRing);

}  // namespace

