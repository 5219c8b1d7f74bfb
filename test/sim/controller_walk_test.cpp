// The controller walking, judged at the controller's level: the paper's experiment on flat
// ground through the run library (the same episode softwalk-sim runs), against stated
// criteria rather than a recorded output.
#include "sim_rig.hpp"

#include "softwalk/run/episode.hpp"

#include <gtest/gtest.h>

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
TEST(ControllerWalk, ZmpLagEstimateSeesSofterServosAsALongerLag) {
  Eigen::Vector2d lag[2];
  for (int k = 0; k < 2; ++k) {
    SimRig rig("scenarios/paper_flat.yaml");
    rig.scenario.world.plant.servo_stiffness_scale = k == 0 ? 1.0 : 0.5;
    run::EpisodeResult r;
    expectPaperFlatWalk(rig, r);
    const ControllerTelemetry& tel = rig.controller().telemetry();
    EXPECT_TRUE(tel.zmp_lag_confident[0] && tel.zmp_lag_confident[1]);
    lag[k] = tel.zmp_lag_estimate_s;
    for (int axis = 0; axis < 2; ++axis) {
      EXPECT_GT(lag[k][axis], 0.01) << "servo scale " << (k == 0 ? 1.0 : 0.5) << ", axis " << axis;
      EXPECT_LT(lag[k][axis], 0.3) << "servo scale " << (k == 0 ? 1.0 : 0.5) << ", axis " << axis;
    }
  }
  EXPECT_GT(lag[1].x(), 1.3 * lag[0].x());
  EXPECT_GT(lag[1].y(), 1.3 * lag[0].y());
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
