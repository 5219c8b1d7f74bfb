// The controller walking, judged at the controller's level: the paper's experiment on flat
// ground through the run library (the same episode softwalk-sim runs), against stated
// criteria rather than a recorded output.
#include "sim_rig.hpp"

#include "softwalk/run/episode.hpp"
#include "softwalk/run/plant_changes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <string>

namespace softwalk::test {
namespace {

// The paper's four steps on flat ground, judged; returns the episode's metrics.
void expectPaperFlatWalk(SimRig& rig, run::EpisodeResult& r) {
  ASSERT_TRUE(rig.start("mujoco", 3)) << rig.error;
  run::EpisodeOptions o;
  o.run_s = rig.scenario.duration_s;
  o.fall = rig.scenario.fall;
  run::RunError error;
  ASSERT_TRUE(run::runEpisode(rig.loop, rig.scenario, o, r, error)) << error.message;

  EXPECT_TRUE(r.completed) << r.failure;
  EXPECT_FALSE(r.fell);
  const ControllerTelemetry& tel = rig.controller().telemetry();
  EXPECT_EQ(tel.steps_completed, 4);
  EXPECT_TRUE(tel.walk_finished);
  EXPECT_EQ(rig.controller().state(), ControllerState::Standing);
  // Paper VI: 4 steps over 20 cm. The true COM moved that far forward...
  const Eigen::Vector3d moved = r.truth.com_pos_world - r.com_start;
  EXPECT_NEAR(moved.x(), 0.20, 0.03);
  EXPECT_LT(std::abs(moved.y()), 0.03);
  // ...and followed the walking pattern within a centimetre, with the measured ZMP in the
  // support area (the paper's tracking on flat ground: millimetres).
  EXPECT_GT(r.metrics.samples, 0);
  EXPECT_LT(r.metrics.comRms(), 0.01);
  EXPECT_LT(r.metrics.zmpRms(), 0.02);
  EXPECT_LT(r.metrics.zmp_outside_ticks, 20);
  EXPECT_LT(r.max_tilt_deg, 3.0);
  // Nothing tripped on the way: not the safety filter, not the controller's failsafe.
  EXPECT_EQ(rig.loop.filter().status().event_count, 0);
  EXPECT_EQ(tel.safety_event, SafetyEvent::None);
  EXPECT_FALSE(r.non_finite);
}

TEST(ControllerWalk, PaperFlatFourStepsTracksTheReferenceAndStaysUp) {
  SimRig rig("scenarios/paper_flat.yaml");
  run::EpisodeResult r;
  expectPaperFlatWalk(rig, r);
  // HRP-4's legs have the closed form: every tick but a rare velocity-limited one uses it.
  EXPECT_GT(r.metrics.ik_ticks, 0);
  EXPECT_GT(static_cast<double>(r.metrics.ik_closed_form_ticks), 0.99 * static_cast<double>(r.metrics.ik_ticks));
}

// The online ZMP-lag estimate (observed only) reads the walk's lag, and a slower plant
// (servos half as stiff, in the simulator only) as a longer one: the same walk, the gains
// untouched.
// The third walk has the servos drop to half mid-walk (plant.servo_changes, at 6 s, in
// the second step): by the end the estimate has seen it.
TEST(ControllerWalk, ZmpLagEstimateSeesSofterServosAsALongerLag) {
  Eigen::Vector2d lag[3];
  for (int k = 0; k < 3; ++k) {
    SimRig rig("scenarios/paper_flat.yaml");
    if (k == 1) rig.scenario.world.plant.servo_stiffness_scale = 0.5;
    if (k == 2) rig.scenario.world.plant.servo_changes = {{6.0, 0.5, 1.0}};
    run::PlantChangeSchedule changes;
    run::EpisodeResult r;
    if (k == 2) {
      ASSERT_TRUE(rig.start("mujoco", 3)) << rig.error;
      changes.init(rig.scenario, rig.simulator());
      run::EpisodeOptions o;
      o.run_s = rig.scenario.duration_s;
      o.fall = rig.scenario.fall;
      o.before_tick = [&] { changes.beforeTick(rig.simulator().data()->time); };
      run::RunError error;
      ASSERT_TRUE(run::runEpisode(rig.loop, rig.scenario, o, r, error)) << error.message;
      EXPECT_TRUE(r.completed) << r.failure;
      run::JsonSummary summary;
      changes.summarize(summary);
      EXPECT_NE(summary.toString().find("\"applied_at_s\": 6"), std::string::npos) << summary.toString();
    } else {
      expectPaperFlatWalk(rig, r);
    }
    const ControllerTelemetry& tel = rig.controller().telemetry();
    EXPECT_TRUE(tel.zmp_lag_confident[0] && tel.zmp_lag_confident[1]);
    lag[k] = tel.zmp_lag_estimate_s;
    for (int axis = 0; axis < 2; ++axis) {
      EXPECT_GT(lag[k][axis], 0.01) << "walk " << k << ", axis " << axis;
      EXPECT_LT(lag[k][axis], 0.3) << "walk " << k << ", axis " << axis;
      // Observe only: the gains keep the scenario's T_p.
      EXPECT_EQ(tel.zmp_lag_design_s[axis], rig.scenario.controller.stabilizer.zmp_com.zmp_lag_s);
    }
  }
  for (int k = 1; k < 3; ++k) {
    EXPECT_GT(lag[k].x(), 1.3 * lag[0].x()) << "walk " << k;
    EXPECT_GT(lag[k].y(), 1.3 * lag[0].y()) << "walk " << k;
  }
}

// Adaptation (controller.zmp_lag_adaptation) from a T_p a quarter of the paper's: the walk
// is the paper's, and the gains have moved to the design ratio times the estimate, the gains in the
// telemetry those of the design T_p it reports.
TEST(ControllerWalk, AdaptiveTpFromAWrongStartWalksAndMovesTheGains) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.controller.stabilizer.zmp_com.zmp_lag_s = 0.0275;
  rig.scenario.controller.zmp_lag_adaptation.enabled = true;
  run::EpisodeResult r;
  expectPaperFlatWalk(rig, r);
  const ControllerTelemetry& tel = rig.controller().telemetry();
  const ZmpLagAdaptationConfig& a = rig.scenario.controller.zmp_lag_adaptation;
  for (int axis = 0; axis < 2; ++axis) {
    const double design = tel.zmp_lag_design_s[axis];
    EXPECT_GT(design, 0.1) << "axis " << axis;
    EXPECT_LE(design, a.max_lag_s) << "axis " << axis;
    // The law has settled: within 25 % of ratio x estimate.
    const double ratio = axis == 0 ? a.design_ratio_x : a.design_ratio_y;
    EXPECT_NEAR(design, std::clamp(ratio * tel.zmp_lag_estimate_s[axis], a.min_lag_s, a.max_lag_s),
                0.25 * design)
        << "axis " << axis;
    ZmpComGains g;
    ASSERT_EQ(computeZmpComGains(rig.controller().stabilizer().zmpCom().poles(),
                                 rig.controller().stabilizer().zmpCom().comHeight(), design, 9.81, g),
              ZmpComStatus::Ok);
    EXPECT_NEAR(tel.zmp_com_gains[static_cast<size_t>(axis)].ki, g.ki, 1e-9) << "axis " << axis;
    EXPECT_NEAR(tel.zmp_com_gains[static_cast<size_t>(axis)].kr3, g.kr3, 1e-9) << "axis " << axis;
  }
}

// A robot whose legs have no closed form (HRP-4 with both hip roll axes moved 2 cm
// forward, so that the hip axes no longer meet; simulator and controller from the same
// URDF) walks as well, on the numerical whole-body solve alone.
TEST(ControllerWalk, ARobotWithoutClosedFormLegsWalksOnTheNumericalSolve) {
  SimRig rig("scenarios/paper_flat.yaml");
  std::ifstream in(rig.scenario.robot.urdf_path);
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  int moved = 0;
  for (const std::string joint : {"R_HIP_R", "L_HIP_R"}) {
    const size_t at = urdf.find("<joint name=\"" + joint + "\"");
    ASSERT_NE(at, std::string::npos) << joint;
    const std::string zero = "<origin xyz=\"0 0 0\"";
    const size_t origin = urdf.find(zero, at);
    ASSERT_NE(origin, std::string::npos) << joint;
    urdf.replace(origin, zero.size(), "<origin xyz=\"0.02 0 0\"");
    ++moved;
  }
  ASSERT_EQ(moved, 2);
  const std::string path = ::testing::TempDir() + "hrp4_offset_hips.urdf";
  std::ofstream(path) << urdf;
  rig.scenario.robot.urdf_path = path;
  run::EpisodeResult r;
  expectPaperFlatWalk(rig, r);
  EXPECT_GT(r.metrics.ik_ticks, 0);
  EXPECT_EQ(r.metrics.ik_closed_form_ticks, 0);
}

// A robot whose COM at half-sitting sits 4 cm behind the middle of its soles (HRP-4 with
// its torso's COM moved back, in the controller's model and the simulated robot alike):
// standing starts from the measured COM, with no jump of the COM reference, and the
// paper's walk goes as usual.
TEST(ControllerWalk, ARobotWithItsComBehindTheSolesStandsAndWalks) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.robot.link_com_offset_m = {{rig.scenario.robot.torso_frame, {{-0.229, 0.0, 0.0}}}};
  ASSERT_TRUE(rig.start("mujoco", 3)) << rig.error;
  hal::SimGroundTruth truth;
  rig.simulator().groundTruth(truth);
  const double mid_x = 0.5 * (truth.sole_pose_world[0].translation().x() + truth.sole_pose_world[1].translation().x());
  ASSERT_LT(truth.com_pos_world.x() - mid_x, -0.039);  // the robot is what the test says
  // The first stabilized tick's COM reference is where the COM is.
  for (int k = 0; k < 3; ++k) ASSERT_EQ(rig.loop.tick().read, hal::HalStatus::Ok);
  ASSERT_EQ(rig.controller().state(), ControllerState::Standing);
  EXPECT_LT((rig.controller().telemetry().reference.com_pos_world.head<2>() -
             rig.controller().estimate().com_pos_world.head<2>()).norm(), 0.005);

  run::EpisodeOptions o;
  o.run_s = rig.scenario.duration_s;
  o.fall = rig.scenario.fall;
  run::EpisodeResult r;
  run::RunError error;
  ASSERT_TRUE(run::runEpisode(rig.loop, rig.scenario, o, r, error)) << error.message;
  EXPECT_TRUE(r.completed) << r.failure;
  EXPECT_EQ(rig.controller().telemetry().steps_completed, 4);
  EXPECT_EQ(rig.loop.filter().status().event_count, 0);
  EXPECT_LT(r.metrics.comRms(), 0.01);
  EXPECT_LT(r.max_tilt_deg, 3.0);
}

}  // namespace
}  // namespace softwalk::test
