// LcmHal::read() and write() allocate nothing of their own in steady state: HRP-4 standing
// in MuJoCo behind the LCM bridge, over memq in one process, 1000 ticks.
//
// memq itself copies every published message onto the heap (lcm_memq.c: the message, its
// data and its channel name), so write() cannot be free of allocations over memq; tcpq
// copies nothing, and the two-process tcpq test (test/lcm/two_process_tcpq.sh) counts zero
// for read() and write() end to end. Here memq's share is measured on a raw publish of
// the same size in the same steady state and must account for every allocation of write().
#if __has_include("softwalk/hal/lcm_hal.hpp")

#include "alloc_counter.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <lcm/lcm.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace softwalk::test {
namespace {

void ignoreMessage(const lcm_recv_buf_t*, const char*, void*) {}

TEST(Allocations, LcmHalReadWriteOverMemq) {
  const RobotDescription robot = loadRobotDescription(SOFTWALK_CONFIG_DIR "/robots/hrp4/robot.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {robot.ft_sensor_frames.left, robot.ft_sensor_frames.right};
  desc.imu_frame = robot.imu_frame;
  desc.control_period_s = 0.005;
  hal::MujocoHalOptions options;
  options.robot = robot;
  hal::MujocoHal sim(options);
  ASSERT_EQ(sim.init(desc), hal::HalStatus::Ok) << sim.lastError();
  ASSERT_EQ(sim.configure(), hal::HalStatus::Ok) << sim.lastError();

  lcm::LCM lcm("memq://");
  hal::LcmBridgeOptions bo;
  bo.lcm = &lcm;
  hal::LcmBridge bridge(sim, desc, bo);
  ASSERT_EQ(bridge.open(), hal::HalStatus::Ok) << bridge.lastError();
  hal::LcmHalOptions ho;
  ho.lcm = &lcm;
  ho.clock = &sim.clock();
  ho.wait_hook = [&] { bridge.service(); };
  hal::LcmHal hal(ho);
  ASSERT_EQ(hal.init(desc), hal::HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.configure(), hal::HalStatus::Ok) << hal.lastError();
  const Eigen::VectorXd q_half = halfSittingPosture(model, robot);
  ASSERT_EQ(sim.setInitialStateOnGround(Eigen::Isometry3d::Identity(), q_half), hal::HalStatus::Ok);
  ASSERT_EQ(hal.activate(), hal::HalStatus::Ok) << hal.lastError();

  const int n = model.numJoints();
  hal::RobotState state;
  state.resize(n, 2);
  hal::JointCommand command, applied;
  command.resize(n);
  applied.resize(n);
  command.position = q_half;

  // memq's own cost of one publish of a command-sized message, one message in flight at a
  // time as in the loop below.
  lcm_t* raw = lcm.getUnderlyingLCM();
  lcm_subscription_t* probe = lcm_subscribe(raw, "SOFTWALK_ALLOC_PROBE", &ignoreMessage, nullptr);
  softwalk_lcm::hal_command_t sized;
  sized.num_joints = n;
  sized.position.assign(static_cast<size_t>(n), 0.0);
  sized.velocity_ff.assign(static_cast<size_t>(n), 0.0);
  sized.torque_ff.assign(static_cast<size_t>(n), 0.0);
  const std::vector<char> bytes(static_cast<size_t>(sized.getEncodedSize()), 0);
  constexpr int kProbes = 200;
  std::size_t probe_allocations = 0;
  for (int k = 0; k < kProbes; ++k) {
    {
      CountAllocations scope;
      lcm_publish(raw, "SOFTWALK_ALLOC_PROBE", bytes.data(), static_cast<unsigned>(bytes.size()));
      if (k >= kProbes / 2) probe_allocations += scope.count();
    }
    lcm_handle(raw);
  }
  lcm_unsubscribe(raw, probe);
  const std::size_t per_publish = probe_allocations / (kProbes / 2);
  EXPECT_EQ(probe_allocations % (kProbes / 2), 0u) << "memq's cost per publish is not constant";
  EXPECT_GE(per_publish, 1u);  // if memq stops copying, tighten this test to zero

  constexpr int kTicks = 1000;
  constexpr int kWarmup = 50;
  std::size_t read_allocations = 0, write_allocations = 0;
  for (int k = 0; k < kTicks; ++k) {
    {
      CountAllocations scope;
      ASSERT_EQ(hal.read(state), hal::HalStatus::Ok) << hal.lastError();
      if (k >= kWarmup) read_allocations += scope.count();
    }
    command.position = q_half;
    command.position[0] += 0.02 * std::sin(0.01 * k);
    command.stamp_ns = state.stamp_ns;
    {
      CountAllocations scope;
      ASSERT_EQ(hal.write(command, applied), hal::HalStatus::Ok) << hal.lastError();
      if (k >= kWarmup) write_allocations += scope.count();
    }
    ASSERT_EQ(bridge.service(), 1);
  }
  ASSERT_TRUE(state.joint_valid.all());
  EXPECT_EQ(hal.counters().stale_reads, 0u);
  EXPECT_EQ(read_allocations, 0u);
  EXPECT_EQ(write_allocations, static_cast<std::size_t>(kTicks - kWarmup) * per_publish)
      << "memq's share is " << per_publish << " per publish";
  std::printf("[ ALLOC    ] LcmHal over memq: read 0, write %zu per tick, all memq's (%zu per publish)\n",
              write_allocations / static_cast<std::size_t>(kTicks - kWarmup), per_publish);
}

}  // namespace
}  // namespace softwalk::test

#endif  // __has_include
