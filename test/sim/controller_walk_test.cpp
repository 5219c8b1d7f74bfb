// The controller walking, judged at the controller's level: the paper's experiment on flat
// ground through the run library (the same episode softwalk-sim runs), against stated
// criteria rather than a recorded output.
#include "sim_rig.hpp"

#include "softwalk/run/episode.hpp"

#include <gtest/gtest.h>

namespace softwalk::test {
namespace {

TEST(ControllerWalk, PaperFlatFourStepsTracksTheReferenceAndStaysUp) {
  SimRig rig("scenarios/paper_flat.yaml");
  ASSERT_TRUE(rig.start("mujoco", 3)) << rig.error;
  run::EpisodeOptions o;
  o.run_s = rig.scenario.duration_s;
  o.fall = rig.scenario.fall;
  run::EpisodeResult r;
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

}  // namespace
}  // namespace softwalk::test
