// The whole-body kinematics alone, and one full controller tick mid-walk (estimator, WPG,
// stabilizer, whole-body kinematics, safety) on HRP-4 walking on soft soles in MuJoCo. The
// simulator runs between ticks; only controller.update() is timed (manual timing).
#include "sim_rig.hpp"

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/whole_body_ik.hpp"

#include <benchmark/benchmark.h>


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
  test::SimRig rig("scenarios/paper_gravel.yaml");
  rig.scenario.controller.walk.parameters.num_steps = 400;  // mid-walk for the whole benchmark
  rig.scenario.controller.walk.parameters.dsp_duration_s = 0.3;
  rig.scenario.controller.walk.parameters.ssp_duration_s = 0.8;
  rig.scenario.world.terrain = sim::TerrainKind::Flat;  // soft soles on flat ground
  if (!rig.start()) {
    st.SkipWithError(rig.error.c_str());
    return;
  }
  bool serviced = true;
  // Stand and start walking before timing.
  for (int k = 0; k < 800; ++k) {
    rig.loop.read();
    rig.loop.update();
    rig.loop.write(serviced);
  }
  for (auto _ : st) {
    rig.loop.read();
    st.SetIterationTime(1e-6 * rig.loop.update());
    rig.loop.write(serviced);
  }
  if (rig.controller().state() != ControllerState::Walking) st.SkipWithError("not walking any more");
}
BENCHMARK(BM_ControlTick)->UseManualTime()->Iterations(4000);

}  // namespace
