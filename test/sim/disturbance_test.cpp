// The simulator's disturbances (scenario keys disturbances.pushes and plant): a push is the
// impulse it says, on the body it names, when its trigger says; a plant mismatch changes
// the simulated robot and never the controller's model.
#include "sim_rig.hpp"

#include "softwalk/run/push_schedule.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace softwalk::test {
namespace {

double urdfMass(const hal::MujocoHal& sim, const std::string& body) {
  return sim.model()->body_mass[mj_name2id(sim.model(), mjOBJ_BODY, body.c_str())];
}

TEST(Plant, MismatchChangesTheSimulatedRobotOnly) {
  SimRig nominal("scenarios/paper_flat.yaml");
  ASSERT_TRUE(nominal.start()) << nominal.error;
  SimRig rig("scenarios/paper_flat.yaml");
  sim::PlantOptions& p = rig.scenario.world.plant;
  p.mass_scale = 1.1;
  p.link_mass_scale = {{"torso", 2.0}};
  p.com_offset_m = {{"torso", {{0.03, -0.02, 0.0}}}};
  p.sole_stiffness_scale = 2.0;
  p.servo_stiffness_scale = 0.5;
  p.servo_damping_scale = 0.7;
  p.friction_scale = 0.8;
  ASSERT_TRUE(rig.start()) << rig.error;

  const hal::MujocoHal& a = nominal.simulator();
  const hal::MujocoHal& b = rig.simulator();
  // Masses: the torso x 1.1 x 2, the others x 1.1, inertia with them.
  const int torso = mj_name2id(b.model(), mjOBJ_BODY, "torso");
  const int pelvis = mj_name2id(b.model(), mjOBJ_BODY, "body");
  EXPECT_NEAR(urdfMass(b, "torso"), 2.2 * urdfMass(a, "torso"), 1e-9);
  EXPECT_NEAR(urdfMass(b, "body"), 1.1 * urdfMass(a, "body"), 1e-9);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(b.model()->body_inertia[3 * pelvis + i], 1.1 * a.model()->body_inertia[3 * pelvis + i], 1e-9);
  // The torso's COM moved by the offset in its link frame (an upright chain at zero: the
  // link frame's axes are the body frame's, MuJoCo's body_ipos).
  EXPECT_NEAR(b.model()->body_ipos[3 * torso] - a.model()->body_ipos[3 * torso], 0.03, 1e-9);
  EXPECT_NEAR(b.model()->body_ipos[3 * torso + 1] - a.model()->body_ipos[3 * torso + 1], -0.02, 1e-9);
  // Servos: kp in the actuator gain, the HAL's servo model with it.
  for (int u = 0; u < b.model()->nu; ++u) {
    EXPECT_NEAR(b.model()->actuator_gainprm[mjNGAIN * u], 0.5 * a.model()->actuator_gainprm[mjNGAIN * u], 1e-9);
    EXPECT_NEAR(b.world().joints[static_cast<size_t>(u)].servo.kd_Nms_per_rad,
                0.7 * a.world().joints[static_cast<size_t>(u)].servo.kd_Nms_per_rad, 1e-12);
  }
  // Soles twice as stiff, friction x 0.8 on the pads.
  EXPECT_NEAR(b.world().sole_model[0].vertical_N_per_m, 2.0 * a.world().sole_model[0].vertical_N_per_m, 1e-6);
  const int pad = mj_name2id(b.model(), mjOBJ_GEOM, (rig.scenario.robot.sole_frames.left + "_pad0").c_str());
  ASSERT_GE(pad, 0);
  EXPECT_NEAR(b.model()->geom_friction[3 * pad], 0.8 * a.model()->geom_friction[3 * pad], 1e-12);

  // The controller's model is the description's, whatever the plant.
  EXPECT_DOUBLE_EQ(rig.controller().model().total_mass_kg, nominal.controller().model().total_mass_kg);
  EXPECT_NEAR(rig.controller().model().total_mass_kg, a.world().total_mass_kg, 1e-9);
  EXPECT_GT(b.world().total_mass_kg, 1.1 * a.world().total_mass_kg);
  EXPECT_DOUBLE_EQ(rig.controller().model().com_height_m, nominal.controller().model().com_height_m);
}

TEST(Plant, AnUnknownLinkIsRefusedByName) {
  SimRig rig("scenarios/paper_flat.yaml");
  rig.scenario.world.plant.com_offset_m = {{"no_such_link", {{0.01, 0.0, 0.0}}}};
  EXPECT_FALSE(rig.start());
  EXPECT_NE(rig.error.find("plant.com_offset_m"), std::string::npos) << rig.error;
  EXPECT_NE(rig.error.find("no_such_link"), std::string::npos) << rig.error;
}

// Runs `rig` tick by tick with `schedule` before each tick until `until_s`, calling
// `each(sim_time_before_tick)` after every tick.
template <typename Each>
void runWithPushes(SimRig& rig, run::PushSchedule& schedule, double until_s, Each each) {
  hal::MujocoHal& sim = rig.simulator();
  const double dt = rig.scenario.timing.control_period_s;
  const long long ticks = std::llround(until_s / dt);
  for (long long k = 0; k < ticks; ++k) {
    const double t = sim.data()->time;
    schedule.beforeTick(rig.controller().telemetry(), t);
    const run::TickResult r = rig.loop.tick();
    ASSERT_EQ(r.read, hal::HalStatus::Ok);
    each(t);
  }
}

TEST(Pushes, TheImpulseActsOverWholeTicksOnItsBodyAndMovesTheRobot) {
  SimRig rig("scenarios/standing.yaml");
  sim::PushConfig push;
  push.at_s = 1.0;
  push.impulse_Ns = {{12.0, 0.0, 0.0}};
  push.duration_s = 0.1;
  rig.scenario.pushes = {push};
  ASSERT_TRUE(rig.start()) << rig.error;
  run::PushSchedule schedule;
  std::string error;
  ASSERT_TRUE(schedule.init(rig.scenario, rig.simulator(), error)) << error;

  const double dt = rig.scenario.timing.control_period_s;
  const int torso = mj_name2id(rig.simulator().model(), mjOBJ_BODY, rig.scenario.robot.torso_frame.c_str());
  Eigen::Vector3d impulse = Eigen::Vector3d::Zero();
  double first = -1.0, last = -1.0;
  double com_vx_before = 0.0, com_vx_after = 0.0;
  hal::SimGroundTruth truth;
  runWithPushes(rig, schedule, 1.5, [&](double t) {
    rig.simulator().groundTruth(truth);
    if (truth.external_force_world.norm() > 0.0) {
      if (first < 0.0) first = t;
      last = t;
      // On the torso only.
      EXPECT_DOUBLE_EQ(rig.simulator().data()->xfrc_applied[6 * torso], truth.external_force_world.x());
    }
    impulse += dt * truth.external_force_world;
    if (std::abs(t - 0.99) < 1e-9) com_vx_before = truth.com_vel_world.x();
    if (std::abs(t - 1.1) < 1e-9) com_vx_after = truth.com_vel_world.x();
  });
  EXPECT_NEAR(first, 1.0, 1e-9);
  EXPECT_NEAR(last, 1.0 + 0.1 - dt, 1e-9);  // 20 ticks of 5 ms
  EXPECT_NEAR(impulse.x(), 12.0, 1e-9);
  EXPECT_NEAR(impulse.y(), 0.0, 1e-12);
  // The push reached the plant: the COM took a good part of J / M forward (the feet's
  // friction and the servos take the rest).
  const double j_over_m = 12.0 / rig.simulator().world().total_mass_kg;
  EXPECT_GT(com_vx_after - com_vx_before, 0.3 * j_over_m);
  EXPECT_LT(com_vx_after - com_vx_before, 1.1 * j_over_m);

  run::JsonSummary summary;
  schedule.summarize(false, -1.0, summary);
  const std::string json = summary.toString();
  EXPECT_NE(json.find("\"pushes_applied\": 1"), std::string::npos) << json;
  EXPECT_NE(json.find("\"survived\": true"), std::string::npos) << json;
  schedule.summarize(true, 1.25, summary);  // a fall after the push: not survived
  EXPECT_NE(summary.toString().find("\"pushes_survived\": 0"), std::string::npos);
  EXPECT_NE(summary.toString().find("\"fell_after_s\": 0.25"), std::string::npos) << summary.toString();
}

// Walk triggers fire in the phase they name, at the fraction they name (to one tick).
void expectTriggerAt(sim::PushTrigger trigger, int step, double fraction) {
  SimRig rig("scenarios/paper_flat.yaml");
  sim::PushConfig push;
  push.trigger = trigger;
  push.step = step;
  push.fraction = fraction;
  push.impulse_Ns = {{0.0, 1.0, 0.0}};  // small: the walk goes on
  rig.scenario.pushes = {push};
  ASSERT_TRUE(rig.start()) << rig.error;
  run::PushSchedule schedule;
  std::string error;
  ASSERT_TRUE(schedule.init(rig.scenario, rig.simulator(), error)) << error;
  const WalkPlan& walk = rig.scenario.controller.walk;
  const double dt = rig.scenario.timing.control_period_s;
  bool seen = false;
  double dsp_start = -1.0;
  WalkingReference at_start;
  WalkingReference previous = rig.controller().telemetry().reference;
  hal::SimGroundTruth truth;
  runWithPushes(rig, schedule, 12.0, [&](double) {
    rig.simulator().groundTruth(truth);
    const WalkingReference& ref = rig.controller().telemetry().reference;
    if (ref.step_index == step && !ref.swinging && dsp_start < 0.0) dsp_start = ref.time_s;
    // The force of this tick was decided from the reference before it.
    if (!seen && truth.external_force_world.norm() > 0.0) {
      seen = true;
      at_start = previous;
    }
    previous = ref;
  });
  ASSERT_TRUE(seen);
  EXPECT_EQ(at_start.step_index, step);
  if (trigger == sim::PushTrigger::SingleSupport) {
    EXPECT_TRUE(at_start.swinging);
    const double per_tick = dt / walk.parameters.ssp_duration_s;
    EXPECT_GE(at_start.swing_progress, fraction);
    EXPECT_LT(at_start.swing_progress, fraction + per_tick + 1e-9);
  } else {
    EXPECT_FALSE(at_start.swinging);
    const double into = at_start.time_s - dsp_start;
    EXPECT_GE(into, fraction * walk.parameters.dsp_duration_s - 1e-9);
    EXPECT_LT(into, fraction * walk.parameters.dsp_duration_s + dt + 1e-9);
  }
}

TEST(Pushes, SingleSupportTriggerFiresAtTheSwingFraction) {
  expectTriggerAt(sim::PushTrigger::SingleSupport, 1, 0.5);
}

TEST(Pushes, DoubleSupportTriggerFiresAtTheFractionOfTheDspBeforeTheStep) {
  expectTriggerAt(sim::PushTrigger::DoubleSupport, 2, 0.25);
}

TEST(Pushes, AnUnknownBodyIsRefusedByName) {
  SimRig rig("scenarios/standing.yaml");
  sim::PushConfig push;
  push.body = "no_such_link";
  rig.scenario.pushes = {push};
  ASSERT_TRUE(rig.start()) << rig.error;
  run::PushSchedule schedule;
  std::string error;
  EXPECT_FALSE(schedule.init(rig.scenario, rig.simulator(), error));
  EXPECT_NE(error.find("disturbances.pushes[0].body"), std::string::npos) << error;
  EXPECT_NE(error.find("no_such_link"), std::string::npos) << error;
}

}  // namespace
}  // namespace softwalk::test
