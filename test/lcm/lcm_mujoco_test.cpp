// HRP-4 in MuJoCo behind the LCM bridge, driven through the LCM HAL over memq in lockstep:
// it stands for 1 s holding half-sitting with every state valid, and the run is the same,
// bit for bit, as driving the MujocoHal directly (one command in, one physics step, one
// state out).
#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstring>
#include <vector>

namespace softwalk::hal {
namespace {

constexpr int kTicks = 200;  // 1 s at 5 ms

struct Hrp4 {
  Hrp4()
      : robot(loadRobotDescription(SOFTWALK_CONFIG_DIR "/robots/hrp4/robot.yaml")),
        model(KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link)),
        q_half(halfSittingPosture(model, robot)) {
    desc.joint_names = model.jointNames();
    desc.ft_sensor_frames = {robot.ft_sensor_frames.left, robot.ft_sensor_frames.right};
    desc.imu_frame = robot.imu_frame;
    desc.control_period_s = 0.005;
    options.robot = robot;
  }
  RobotDescription robot;
  KinematicModel model;
  Eigen::VectorXd q_half;
  HalDescription desc;
  MujocoHalOptions options;
};

/// Base pose away from the origin and yawed (frame mix-ups show there).
Eigen::Isometry3d basePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(2.1, -1.4, 0.8);
  pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

struct Trace {
  std::vector<double> q;  ///< every tick's joint positions, then stamps
  std::vector<double> qpos_qvel_end;
};

void recordEnd(const MujocoHal& sim, Trace& trace) {
  const mjModel* m = sim.model();
  const mjData* d = sim.data();
  trace.qpos_qvel_end.assign(d->qpos, d->qpos + m->nq);
  trace.qpos_qvel_end.insert(trace.qpos_qvel_end.end(), d->qvel, d->qvel + m->nv);
}

void runDirect(const Hrp4& h, Trace& trace) {
  MujocoHal sim(h.options);
  ASSERT_EQ(sim.init(h.desc), HalStatus::Ok) << sim.lastError();
  ASSERT_EQ(sim.configure(), HalStatus::Ok) << sim.lastError();
  ASSERT_EQ(sim.setInitialStateOnGround(basePose(), h.q_half), HalStatus::Ok) << sim.lastError();
  ASSERT_EQ(sim.activate(), HalStatus::Ok) << sim.lastError();
  const int n = h.model.numJoints();
  RobotState state;
  state.resize(n, 2);
  JointCommand command, applied;
  command.resize(n);
  applied.resize(n);
  command.position = h.q_half;
  for (int k = 0; k < kTicks; ++k) {
    ASSERT_EQ(sim.read(state), HalStatus::Ok);
    for (int i = 0; i < n; ++i) trace.q.push_back(state.joint_position[i]);
    trace.q.push_back(static_cast<double>(state.stamp_ns));
    command.stamp_ns = state.stamp_ns;
    ASSERT_EQ(sim.write(command, applied), HalStatus::Ok);
  }
  recordEnd(sim, trace);
}

TEST(LcmMujoco, Hrp4StandsThroughLcmBridgeAndMatchesTheDirectRun) {
  const Hrp4 h;
  Trace direct;
  ASSERT_NO_FATAL_FAILURE(runDirect(h, direct));

  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  MujocoHal sim(h.options);
  ASSERT_EQ(sim.init(h.desc), HalStatus::Ok) << sim.lastError();
  ASSERT_EQ(sim.configure(), HalStatus::Ok) << sim.lastError();
  LcmBridgeOptions bo;
  bo.lcm = &lcm;
  LcmBridge bridge(sim, h.desc, bo);
  ASSERT_EQ(bridge.open(), HalStatus::Ok) << bridge.lastError();

  LcmHalOptions ho;
  ho.lcm = &lcm;
  ho.clock = &sim.clock();  // one process: the host's clock is the simulator's
  ho.wait_hook = [&] { bridge.service(); };
  LcmHal hal(ho);
  ASSERT_EQ(hal.init(h.desc), HalStatus::Ok) << hal.lastError();
  ASSERT_EQ(hal.configure(), HalStatus::Ok) << hal.lastError();
  // The bridge's owner places the robot while the backend is Inactive.
  ASSERT_EQ(sim.setInitialStateOnGround(basePose(), h.q_half), HalStatus::Ok) << sim.lastError();
  ASSERT_EQ(hal.activate(), HalStatus::Ok) << hal.lastError();
  SimGroundTruth truth0;
  sim.groundTruth(truth0);

  const int n = h.model.numJoints();
  RobotState state;
  state.resize(n, 2);
  JointCommand command, applied;
  command.resize(n);
  applied.resize(n);
  command.position = h.q_half;
  Trace via_lcm;
  int invalid = 0;
  double max_posture_error = 0.0;
  for (int k = 0; k < kTicks; ++k) {
    ASSERT_EQ(hal.read(state), HalStatus::Ok) << hal.lastError();
    invalid += static_cast<int>((!state.joint_valid).count());
    for (JointStatus s : state.joint_status) invalid += s != JointStatus::Ok;
    invalid += !state.force_torque[0].valid + !state.force_torque[1].valid + !state.imu.valid;
    for (int i = 0; i < n; ++i) via_lcm.q.push_back(state.joint_position[i]);
    via_lcm.q.push_back(static_cast<double>(state.stamp_ns));
    max_posture_error = std::max(max_posture_error, (state.joint_position - h.q_half).cwiseAbs().maxCoeff());
    command.stamp_ns = state.stamp_ns;
    ASSERT_EQ(hal.write(command, applied), HalStatus::Ok) << hal.lastError();
    ASSERT_EQ(bridge.service(), 1);  // exactly the one command
  }
  recordEnd(sim, via_lcm);

  EXPECT_EQ(invalid, 0);
  EXPECT_EQ(hal.counters().stale_reads, 0u);
  EXPECT_EQ(hal.counters().rejected(), 0u);
  EXPECT_EQ(hal.counters().late_states, 0u);
  EXPECT_EQ(bridge.counters().rejected(), 0u);
  EXPECT_EQ(bridge.counters().commands_applied, static_cast<uint64_t>(kTicks));
  EXPECT_EQ(sim.physicsSteps(), kTicks * sim.substeps());

  // Standing: the posture held, the base where it was placed, upright.
  SimGroundTruth truth;
  sim.groundTruth(truth);
  EXPECT_LT(max_posture_error, 0.05);
  EXPECT_LT((truth.base_pose_world.translation() - truth0.base_pose_world.translation()).norm(), 0.02);
  const double tilt = std::acos(std::min(1.0, truth.base_pose_world.linear()(2, 2)));
  EXPECT_LT(tilt, 2.0 * M_PI / 180.0);
  const double weight_N = (truth.contact_force_world[0] + truth.contact_force_world[1]).z();
  EXPECT_GT(weight_N, 100.0);  // on its feet

  // Lockstep: the same states and the same final physics state, bit for bit.
  ASSERT_EQ(via_lcm.q.size(), direct.q.size());
  EXPECT_EQ(std::memcmp(via_lcm.q.data(), direct.q.data(), direct.q.size() * sizeof(double)), 0);
  ASSERT_EQ(via_lcm.qpos_qvel_end.size(), direct.qpos_qvel_end.size());
  EXPECT_EQ(std::memcmp(via_lcm.qpos_qvel_end.data(), direct.qpos_qvel_end.data(),
                        direct.qpos_qvel_end.size() * sizeof(double)),
            0);
  EXPECT_EQ(sim.warningCount(), 0) << sim.lastWarning();

  ASSERT_EQ(hal.deactivate(), HalStatus::Ok) << hal.lastError();
  EXPECT_EQ(sim.lifecycleState(), LifecycleState::Inactive);
}

}  // namespace
}  // namespace softwalk::hal
