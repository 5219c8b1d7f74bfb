// The whole-body kinematics alone, and one full controller tick mid-walk (estimator, WPG,
// stabilizer, whole-body kinematics, safety) on HRP-4 walking on soft soles in MuJoCo. The
// simulator runs between ticks; only controller.update() is timed (manual timing).
#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/whole_body_ik.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

namespace {

using namespace softwalk;

const std::string kConfig = SOFTWALK_CONFIG_DIR;

void BM_WholeBodyIK(benchmark::State& st) {
  const RobotDescription robot = loadRobotDescription(kConfig + "/robots/hrp4/robot.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
  WholeBodyIk ik;
  ik.init(model, robot, WholeBodyIkConfig{});
  Eigen::VectorXd q = ik.halfSitting();
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(100.0, 20.0, 0.75);
  KinematicData data(model);
  forwardKinematics(model, data, base, q);
  WholeBodyIkTargets t;
  for (Side s : kSides) {
    t.sole_pose_world[static_cast<size_t>(index(s))] =
        framePose(data, model.frameIndex(robot.sole_frames[s]));
  }
  const Eigen::Vector3d com0 = centerOfMass(data);
  const Eigen::Vector3d lift0 = t.sole_pose_world[1].translation();
  t.in_contact = {true, false};
  long k = 0;
  for (auto _ : st) {
    // A walking-like target: the COM sways and the right foot swings, warm-started.
    const double phase = 0.005 * static_cast<double>(k++ % 400);
    t.com_pos_world = com0 + Eigen::Vector3d(0.01 * phase, 0.04 * std::sin(3.0 * phase), 0.0);
    t.sole_pose_world[1].translation() = lift0 + Eigen::Vector3d(0.05 * phase, 0.0, 0.03 * std::sin(1.5 * phase));
    WholeBodyIkResult r = ik.solve(t, base, q);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_WholeBodyIK);

void BM_ControlTick(benchmark::State& st) {
  Scenario sc = loadScenario(kConfig + "/scenarios/paper_gravel.yaml");
  sc.controller.walk.parameters.num_steps = 400;  // mid-walk for the whole benchmark
  sc.controller.walk.parameters.dsp_duration_s = 0.3;
  sc.controller.walk.parameters.ssp_duration_s = 0.8;
  const KinematicModel model = KinematicModel::fromUrdfFile(sc.robot.urdf_path, sc.robot.base_link);
  Controller controller;
  controller.init(model, sc.robot, sc.controller);
  hal::MujocoHalOptions options;
  options.robot = sc.robot;
  options.world.timestep_s = sc.timing.physics_step_s;
  options.world.sole = sim::SoleKind::SoftPads;
  options.world.terrain = sim::TerrainKind::Flat;
  auto hal = std::make_unique<hal::MujocoHal>(options);
  hal::HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {sc.robot.ft_sensor_frames.left, sc.robot.ft_sensor_frames.right};
  desc.imu_frame = sc.robot.imu_frame;
  desc.control_period_s = sc.timing.control_period_s;
  if (hal->init(desc) != hal::HalStatus::Ok || hal->configure() != hal::HalStatus::Ok ||
      hal->setInitialStateOnGround(Eigen::Isometry3d::Identity(), controller.halfSitting()) !=
          hal::HalStatus::Ok ||
      hal->activate() != hal::HalStatus::Ok) {
    st.SkipWithError(hal->lastError());
    return;
  }
  hal::RobotState state;
  state.resize(model.numJoints(), 2);
  hal::JointCommand command, applied;
  command.resize(model.numJoints());
  applied.resize(model.numJoints());
  // Stand and start walking before timing.
  for (int k = 0; k < 800; ++k) {
    hal->read(state);
    controller.update(state, command);
    hal->write(command, applied);
  }
  for (auto _ : st) {
    hal->read(state);
    const auto t0 = std::chrono::steady_clock::now();
    controller.update(state, command);
    const auto t1 = std::chrono::steady_clock::now();
    st.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    hal->write(command, applied);
  }
  if (controller.state() != ControllerState::Walking) st.SkipWithError("not walking any more");
}
BENCHMARK(BM_ControlTick)->UseManualTime()->Iterations(4000);

}  // namespace
