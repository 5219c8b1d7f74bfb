// The real-time side of the live telemetry: TelemetryPublisher::push() allocates nothing,
// over 10,000 ticks, whether the record is queued, decimated away or dropped on a full ring.
// The publisher runs without its thread (drain() between batches, outside the counted
// scopes): the counter sees every thread's allocations, and the publisher side is allowed
// to allocate.
#include "alloc_counter.hpp"

#include "softwalk/telemetry/telemetry_publisher.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace softwalk::test {
namespace {

constexpr int kTicks = 10000;
constexpr int kJoints = 34;  // HRP-4's actuated joints
constexpr size_t kRing = 256;

TEST(Allocations, TelemetryHandoff) {
  sim::TelemetryLogMetadata meta;
  meta.control_period_s = 0.005;
  for (int j = 0; j < kJoints; ++j) meta.joint_names.push_back("J" + std::to_string(j));
  sim::TelemetryPublisherOptions options;
  options.lcm_url = "memq://";
  options.start_thread = false;
  options.ring_capacity = kRing;
  options.decimation.fill(3);  // two ticks in three are due on no channel
  options.decimation[static_cast<size_t>(sim::LogChannel::Metadata)] = 0;
  sim::TelemetryPublisher publisher;
  publisher.start(meta, options);

  hal::RobotState state;
  state.resize(kJoints, 2);
  hal::JointCommand desired, applied;
  desired.resize(kJoints);
  applied.resize(kJoints);
  ControllerTelemetry tel;
  EstimatorOutput est;
  hal::SimGroundTruth truth;

  size_t allocations = 0;
  int k = 0;
  while (k < kTicks) {
    {
      CountAllocations scope;
      // 1000 ticks, 334 of them due: the last pushes of each batch find the ring full.
      for (int b = 0; b < 1000 && k < kTicks; ++b, ++k) {
        const double t = 0.005 * k;
        state.joint_position.setConstant(std::sin(t));
        desired.position.setConstant(std::cos(t));
        tel.reference.com_pos_world = Eigen::Vector3d(20.0 + t, -5.0, 0.78);
        est.com_pos_world = tel.reference.com_pos_world;
        truth.stamp_ns = static_cast<int64_t>(k) * 5'000'000;
        publisher.push(k, truth.stamp_ns, state, desired, applied, tel, est, truth, 300.0 + k % 7);
      }
      allocations += scope.count();
    }
    publisher.drain();  // outside the counted scope: encoding and publishing may allocate
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(publisher.queued(), 0);
  EXPECT_GT(publisher.dropped(), 0);  // the full-ring path was taken too
  EXPECT_EQ(publisher.queued() + publisher.dropped() + publisher.decimated(), kTicks);
}

}  // namespace
}  // namespace softwalk::test

