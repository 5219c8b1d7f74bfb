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

// A walking-like target for the whole-body kinematics of HRP-4: the COM sways and the
// right foot swings, warm-started tick after tick. consistent_torso: the torso target is
// the one the pelvis target and the posture give (as the controller asks), so that the
// closed-form legs apply; otherwise an upright torso, which only the numerical path meets.
void runWholeBodyIk(benchmark::State& st, bool consistent_torso) {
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
  if (consistent_torso) t.torso_orientation_world = framePose(data, ik.torsoFrame()).linear();
  const Eigen::Vector3d com0 = centerOfMass(data);
  const Eigen::Vector3d lift0 = t.sole_pose_world[1].translation();
  t.in_contact = {true, false};
  long k = 0;
  long closed_form = 0;
  for (auto _ : st) {
    const double phase = 0.005 * static_cast<double>(k++ % 400);
    t.com_pos_world = com0 + Eigen::Vector3d(0.01 * phase, 0.04 * std::sin(3.0 * phase), 0.0);
    t.sole_pose_world[1].translation() = lift0 + Eigen::Vector3d(0.05 * phase, 0.0, 0.03 * std::sin(1.5 * phase));
    WholeBodyIkResult r = ik.solve(t, base, q);
    closed_form += (r.flags & kIkClosedForm) != 0 ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  // The ticks on the path the benchmark names (the wrap-around of the motion every 400
  // ticks is a jump beyond the velocity budget, which the numerical path takes).
  const double share = static_cast<double>(closed_form) / static_cast<double>(std::max(1L, k));
  st.counters["closed_form_share"] = share;
  if (consistent_torso ? share < 0.95 : share > 0.0) st.SkipWithError("not the intended IK path");
}

/// The numerical (general) path: Levenberg-Marquardt on the 36 coordinates.
void BM_WholeBodyIK(benchmark::State& st) { runWholeBodyIk(st, false); }
BENCHMARK(BM_WholeBodyIK);

/// The closed-form legs (leg_ik.hpp) and a Newton loop on the pelvis position.
void BM_WholeBodyIKClosedForm(benchmark::State& st) { runWholeBodyIk(st, true); }
BENCHMARK(BM_WholeBodyIKClosedForm);

void runControlTick(benchmark::State& st, bool step_adjustment, bool adaptive_tp = false,
                    double adaptation_rate_per_s = 1.0) {
  test::SimRig rig("scenarios/paper_gravel.yaml");
  rig.scenario.controller.walk.parameters.num_steps = 400;  // mid-walk for the whole benchmark
  rig.scenario.controller.walk.parameters.dsp_duration_s = 0.3;
  rig.scenario.controller.walk.parameters.ssp_duration_s = 0.8;
  rig.scenario.world.terrain = sim::TerrainKind::Flat;  // soft soles on flat ground
  if (step_adjustment) {
    // As in the allocation test: a sole shrunk for the DCM test by 6 cm, and the whole DCM
    // offset applied, make every swing run the capture check and move its landing, the
    // walking pattern refilling its preview (the worst case, not a push's few ticks).
    rig.scenario.controller.step_adjustment.enabled = true;
    rig.scenario.controller.step_adjustment.ankle_margin_m = 0.06;
    rig.scenario.controller.step_adjustment.minimal_step = false;
    rig.scenario.controller.stabilizer.distribution.whole_hull = true;
  }
  // Online T_p: the gains recomputed from the lag estimate every tick (issue 15 allows
  // 2 us for the estimate and the adaptation together).
  rig.scenario.controller.zmp_lag_adaptation.enabled = adaptive_tp;
  rig.scenario.controller.zmp_lag_adaptation.max_log_rate_per_s = adaptation_rate_per_s;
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
  if (step_adjustment) st.counters["steps_adjusted"] = rig.controller().telemetry().steps_adjusted;
}

void BM_ControlTick(benchmark::State& st) { runControlTick(st, false); }
BENCHMARK(BM_ControlTick)->UseManualTime()->Iterations(4000);

/// The same walk with the ZMP-COM gains adapted online (controller.zmp_lag_adaptation).
void BM_ControlTickAdaptiveTp(benchmark::State& st) { runControlTick(st, false, true); }
BENCHMARK(BM_ControlTickAdaptiveTp)->UseManualTime()->Iterations(4000);

/// The adaptation's own cost: the law and the new gains every tick, but at a rate bound of
/// 1e-3 / s the gains hardly move, so the walk (and the kinematics' work) is
/// BM_ControlTick's. The difference to BM_ControlTick is what the adaptation adds; that of
/// BM_ControlTickAdaptiveTp also holds the different walk the adapted gains make.
void BM_ControlTickAdaptiveTpSameWalk(benchmark::State& st) { runControlTick(st, false, true, 1e-3); }
BENCHMARK(BM_ControlTickAdaptiveTpSameWalk)->UseManualTime()->Iterations(4000);

/// The same walk with step adjustment on and adjusting every swing, and the whole hull.
void BM_ControlTickStepAdjustment(benchmark::State& st) { runControlTick(st, true); }
BENCHMARK(BM_ControlTickStepAdjustment)->UseManualTime()->Iterations(4000);

}  // namespace
