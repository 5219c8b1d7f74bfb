// Whole-body kinematics on HRP-4: reachable targets are met exactly, limits always hold,
// unreachable targets give a bounded best effort, walking-like motions are tracked
// smoothly. Errors are measured by an independent forward kinematics of the output, not
// read back from the solver's own report. Everything happens about 100 m from the world
// origin with yawed feet.
#include "softwalk/whole_body_ik.hpp"

#include "hrp4_model.hpp"

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

namespace softwalk {
namespace {

Eigen::Vector3d rotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d rotZ(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

using test::hrp4;

// Errors of a configuration against targets, by our own FK.
struct Errors {
  double foot_pos = 0.0;  // max over both feet
  double foot_rot = 0.0;
  double com = 0.0;
};

Errors measure(const WholeBodyIk& ik, const WholeBodyIkTargets& t, const Eigen::Isometry3d& base,
               const Eigen::VectorXd& q) {
  const KinematicModel& model = hrp4().model;
  KinematicData data(model);
  EXPECT_TRUE(forwardKinematics(model, data, base, q));
  Errors e;
  for (Side s : kSides) {
    const Eigen::Isometry3d& X = framePose(data, ik.soleFrame(s));
    const Eigen::Isometry3d& X_des = t.sole_pose_world[static_cast<size_t>(index(s))];
    e.foot_pos = std::max(e.foot_pos, (X.translation() - X_des.translation()).norm());
    e.foot_rot = std::max(e.foot_rot, rotationLog(X_des.linear() * X.linear().transpose()).norm());
  }
  e.com = (centerOfMass(data) - t.com_pos_world).norm();
  return e;
}

// Targets that the configuration (base, q) meets exactly: all tasks from its own FK.
WholeBodyIkTargets targetsFrom(const WholeBodyIk& ik, const Eigen::Isometry3d& base,
                               const Eigen::VectorXd& q) {
  const KinematicModel& model = hrp4().model;
  KinematicData data(model);
  EXPECT_TRUE(forwardKinematics(model, data, base, q));
  WholeBodyIkTargets t;
  for (Side s : kSides)
    t.sole_pose_world[static_cast<size_t>(index(s))] = framePose(data, ik.soleFrame(s));
  t.com_pos_world = centerOfMass(data);
  t.torso_orientation_world = framePose(data, ik.torsoFrame()).linear();
  t.pelvis_orientation_world = base.linear();
  return t;
}

Eigen::Isometry3d farBase(double yaw) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(71.3, -68.2, 0.74);
  base.linear() = rotZ(yaw);
  return base;
}

// Within-limit configuration: half-sitting plus uniform noise of +-spread per joint.
Eigen::VectorXd randomNearHalfSitting(const WholeBodyIk& ik, std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  Eigen::VectorXd q = ik.halfSitting();
  for (int j = 0; j < q.size(); ++j) q[j] += u(rng);
  return q.cwiseMax(ik.lowerLimit()).cwiseMin(ik.upperLimit());
}

void expectWithinLimits(const WholeBodyIk& ik, const Eigen::VectorXd& q) {
  for (int j = 0; j < q.size(); ++j) {
    ASSERT_TRUE(std::isfinite(q[j]));
    ASSERT_GE(q[j], ik.lowerLimit()[j]) << hrp4().model.jointNames()[static_cast<size_t>(j)];
    ASSERT_LE(q[j], ik.upperLimit()[j]) << hrp4().model.jointNames()[static_cast<size_t>(j)];
  }
}

// Per-joint budget of one tick, from the URDF (independent of the solver's own copy).
Eigen::VectorXd tickBudget(const WholeBodyIkConfig& config) {
  return hrp4().model.jointVelocityLimit() * config.velocity_limit_scale * config.dt_s;
}

void expectWithinBudget(const Eigen::VectorXd& q_before, const Eigen::VectorXd& q_after,
                        const Eigen::VectorXd& budget) {
  for (int j = 0; j < q_before.size(); ++j)
    ASSERT_LE(std::abs(q_after[j] - q_before[j]), budget[j] * (1.0 + 1e-12) + 1e-15)
        << hrp4().model.jointNames()[static_cast<size_t>(j)];
}

// A standing start: half-sitting with upright torso and pelvis targets between the feet.
struct Standing {
  Eigen::Isometry3d base;
  Eigen::VectorXd q;
  WholeBodyIkTargets targets;
};

Standing halfSittingStance(const WholeBodyIk& ik, double yaw) {
  Standing s;
  s.base = farBase(yaw);
  s.q = ik.halfSitting();
  s.targets = targetsFrom(ik, s.base, s.q);
  s.targets.torso_orientation_world = uprightOrientationBetween(
      s.targets.sole_pose_world[0].linear(), s.targets.sole_pose_world[1].linear());
  s.targets.pelvis_orientation_world = s.targets.torso_orientation_world;
  return s;
}

TEST(WholeBodyIk, InitValidatesConfigAndNames) {
  WholeBodyIk ik;
  WholeBodyIkConfig bad;
  bad.max_iterations = 0;
  EXPECT_THROW(ik.init(hrp4().model, hrp4().robot, bad), std::invalid_argument);
  bad = {};
  bad.com_weight.y() = -1.0;
  EXPECT_THROW(ik.init(hrp4().model, hrp4().robot, bad), std::invalid_argument);
  bad = {};
  bad.dt_s = 0.0;
  EXPECT_THROW(ik.init(hrp4().model, hrp4().robot, bad), std::invalid_argument);
  bad = {};
  bad.damping_min = 0.0;
  EXPECT_THROW(ik.init(hrp4().model, hrp4().robot, bad), std::invalid_argument);
  bad = {};
  bad.position_limit_margin_rad = 1.0;  // more than half of the knee's range
  EXPECT_THROW(ik.init(hrp4().model, hrp4().robot, bad), std::invalid_argument);
  RobotDescription robot = hrp4().robot;
  robot.sole_frames.right = "no_such_frame";
  EXPECT_THROW(ik.init(hrp4().model, robot, {}), std::invalid_argument);
  robot = hrp4().robot;
  robot.leg_joints[0].push_back("NO_SUCH_JOINT");
  EXPECT_THROW(ik.init(hrp4().model, robot, {}), std::invalid_argument);
  EXPECT_FALSE(ik.initialized());

  ik.init(hrp4().model, hrp4().robot, {});
  EXPECT_TRUE(ik.initialized());
  // Half-sitting from the YAML, in radians.
  const int knee = hrp4().model.jointIndex("L_KNEE_P");
  EXPECT_NEAR(ik.halfSitting()[knee], 41.2 * M_PI / 180.0, 1e-12);
  // Legs carry no posture weight by default, the upper body does.
  EXPECT_EQ(ik.postureWeights()[knee], 0.0);
  EXPECT_GT(ik.postureWeights()[hrp4().model.jointIndex("R_ELBOW_P")], 0.0);
}

TEST(WholeBodyIk, SolveBeforeInitAndInvalidInputLeaveStateUntouched) {
  WholeBodyIk ik;
  WholeBodyIkTargets t;
  Eigen::Isometry3d base = farBase(0.3);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(hrp4().model.numJoints(), 0.1);
  const Eigen::VectorXd q0 = q;
  EXPECT_EQ(ik.solve(t, base, q).flags, kIkNotInitialized);

  ik.init(hrp4().model, hrp4().robot, {});
  Standing s = halfSittingStance(ik, 0.3);
  s.targets.com_pos_world.x() = std::nan("");
  WholeBodyIkResult r = ik.solve(s.targets, base, q);
  EXPECT_EQ(r.flags, kIkInvalidInput);
  EXPECT_FALSE(r.valid());
  EXPECT_EQ(q, q0);
  EXPECT_TRUE(base.isApprox(farBase(0.3), 0.0));

  s = halfSittingStance(ik, 0.3);
  Eigen::VectorXd wrong_size = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(ik.solve(s.targets, base, wrong_size).flags, kIkInvalidInput);
  Eigen::VectorXd posture = Eigen::VectorXd::Zero(2);
  s.targets.posture = &posture;
  EXPECT_EQ(ik.solve(s.targets, base, q).flags, kIkInvalidInput);
  EXPECT_EQ(q, q0);
}

TEST(WholeBodyIk, UprightOrientationIsTheMeanHeadingWithoutTilt) {
  // Pitch after roll keeps the sole's x axis in its vertical heading plane.
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(-0.15, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  // Headings at +179 and -179 deg: the mean is 180 deg, not 0.
  const Eigen::Matrix3d R = uprightOrientationBetween(rotZ(M_PI - 0.0175) * tilt,
                                                      rotZ(-M_PI + 0.0175) * tilt);
  EXPECT_NEAR(R(2, 2), 1.0, 1e-12);  // upright: z axis vertical
  EXPECT_NEAR(R(0, 0), -1.0, 1e-12);
  const Eigen::Matrix3d R2 = uprightOrientationBetween(rotZ(0.3), rotZ(0.5));
  EXPECT_TRUE(R2.isApprox(rotZ(0.4), 1e-12));
}

// Random reachable targets from FK of random configurations near half-sitting; start
// from half-sitting with the base off by 5 cm and 0.1 rad. Without the velocity limit,
// one solve reaches 1e-6 m / 1e-6 rad in at most 8 iterations (5 seen).
TEST(WholeBodyIk, ReachesRandomReachableTargetsExactly) {
  WholeBodyIkConfig config;
  config.limit_joint_velocity = false;
  config.max_iterations = 20;
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int worst_iterations = 0;
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Isometry3d base_goal = farBase(M_PI * u(rng));
    base_goal.linear() = base_goal.linear() *
                         Eigen::AngleAxisd(0.1 * u(rng), Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::VectorXd q_goal = randomNearHalfSitting(ik, rng, 0.15);
    const WholeBodyIkTargets t = targetsFrom(ik, base_goal, q_goal);

    Eigen::Isometry3d base = base_goal;
    base.translation() += Eigen::Vector3d(0.05, -0.03, 0.02);
    base.linear() = rotZ(0.1) * base.linear();
    Eigen::VectorXd q = ik.halfSitting();
    const WholeBodyIkResult r = ik.solve(t, base, q);
    ASSERT_TRUE(r.converged()) << "trial " << trial << " flags " << r.flags;
    const Errors e = measure(ik, t, base, q);
    EXPECT_LT(e.foot_pos, 1e-6) << trial;
    EXPECT_LT(e.foot_rot, 1e-6) << trial;
    EXPECT_LT(e.com, 1e-6) << trial;
    // The report agrees with the independent measurement.
    EXPECT_NEAR(std::max(r.sole_position_error_m[0], r.sole_position_error_m[1]), e.foot_pos, 1e-9);
    EXPECT_NEAR(r.com_error_m, e.com, 1e-9);
    expectWithinLimits(ik, q);
    worst_iterations = std::max(worst_iterations, r.iterations);
  }
  std::printf("reachable targets: at most %d iterations\n", worst_iterations);
  EXPECT_LE(worst_iterations, 8);
}

// Same kind of targets, velocity limit on (5 iterations per tick): converges within
// 50 ticks (0.25 s; 19 seen: the joints move up to ~0.3 rad at 2.6-6 rad/s), every
// tick within the joint budget.
TEST(WholeBodyIk, ConvergesOverTicksUnderTheVelocityLimit) {
  WholeBodyIkConfig config;  // defaults: 5 iterations, dt 5 ms, velocity limit on
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  const Eigen::VectorXd budget = tickBudget(config);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int worst_ticks = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Isometry3d base_goal = farBase(M_PI * u(rng));
    const WholeBodyIkTargets t = targetsFrom(ik, base_goal, randomNearHalfSitting(ik, rng, 0.15));
    Eigen::Isometry3d base = base_goal;
    Eigen::VectorXd q = ik.halfSitting();
    int ticks = 0;
    WholeBodyIkResult r;
    for (; ticks < 50; ++ticks) {
      const Eigen::VectorXd q_before = q;
      r = ik.solve(t, base, q);
      expectWithinBudget(q_before, q, budget);
      expectWithinLimits(ik, q);
      if (r.converged()) break;
    }
    ASSERT_TRUE(r.converged()) << "trial " << trial;
    const Errors e = measure(ik, t, base, q);
    EXPECT_LT(std::max({e.foot_pos, e.com, e.foot_rot}), 1e-6);
    worst_ticks = std::max(worst_ticks, ticks + 1);
  }
  std::printf("velocity-limited convergence: at most %d ticks\n", worst_ticks);
}

// Thousands of random targets, many far out of reach, one tick each from the previous
// output: never outside the position limits or the tick budget, never non-finite.
TEST(WholeBodyIk, LimitsHoldForThousandsOfRandomTargets) {
  WholeBodyIkConfig config;
  config.position_limit_margin_rad = 0.01;
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  const Eigen::VectorXd budget = tickBudget(config);
  for (int j = 0; j < hrp4().model.numJoints(); ++j) {
    EXPECT_NEAR(ik.lowerLimit()[j], hrp4().model.jointLower()[j] + 0.01, 1e-15);
    EXPECT_NEAR(ik.upperLimit()[j], hrp4().model.jointUpper()[j] - 0.01, 1e-15);
  }
  const Standing s = halfSittingStance(ik, -2.0);
  Eigen::Isometry3d base = s.base;
  Eigen::VectorXd q = s.q;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto randomRotation = [&](double max_angle) {
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    return Eigen::AngleAxisd(max_angle * u(rng), axis).toRotationMatrix();
  };
  int unreachable = 0;
  for (int k = 0; k < 3000; ++k) {
    WholeBodyIkTargets t = s.targets;
    const double reach = (k % 3 == 0) ? 0.8 : 0.1;  // every third target mostly unreachable
    for (auto& X : t.sole_pose_world) {
      X.translation() += reach * Eigen::Vector3d(u(rng), u(rng), u(rng));
      X.linear() = randomRotation(reach * 2.0) * X.linear();
    }
    t.in_contact = {u(rng) > -0.5, u(rng) > -0.5};
    t.com_pos_world += reach * Eigen::Vector3d(u(rng), u(rng), u(rng));
    t.torso_orientation_world = randomRotation(0.5) * t.torso_orientation_world;
    const Eigen::VectorXd q_before = q;
    const WholeBodyIkResult r = ik.solve(t, base, q);
    ASSERT_TRUE(r.valid());
    expectWithinLimits(ik, q);
    expectWithinBudget(q_before, q, budget);
    ASSERT_TRUE(base.matrix().allFinite());
    ASSERT_TRUE(std::isfinite(r.cost));
    if (!r.converged()) ++unreachable;
  }
  EXPECT_GT(unreachable, 500);  // the test did exercise unreachable targets
}

// A foot 0.5 m below where the leg can reach: the output is finite, within limits and
// budget, flagged, the cost never increases, and the leg ends stretched towards it.
class UnreachableFoot : public ::testing::TestWithParam<bool> {};

TEST_P(UnreachableFoot, GivesBoundedBestEffort) {
  const bool in_contact = GetParam();
  WholeBodyIkConfig config;
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  const Eigen::VectorXd budget = tickBudget(config);
  Standing s = halfSittingStance(ik, 2.5);
  WholeBodyIkTargets t = s.targets;
  t.sole_pose_world[index(Side::Right)].translation().z() -= 0.5;
  t.in_contact[index(Side::Right)] = in_contact;
  const double initial_error = measure(ik, t, s.base, s.q).foot_pos;
  double last_cost = std::numeric_limits<double>::infinity();
  WholeBodyIkResult r;
  for (int tick = 0; tick < 400; ++tick) {
    const Eigen::VectorXd q_before = s.q;
    r = ik.solve(t, s.base, s.q);
    ASSERT_TRUE(r.valid());
    EXPECT_FALSE(r.converged());
    EXPECT_NE(r.flags & (kIkStalled | kIkMaxIterations), 0u);
    EXPECT_LE(r.cost, last_cost * (1.0 + 1e-12)) << "tick " << tick;
    last_cost = r.cost;
    expectWithinLimits(ik, s.q);
    expectWithinBudget(q_before, s.q, budget);
    ASSERT_TRUE(s.base.matrix().allFinite());
  }
  const KinematicModel& model = hrp4().model;
  KinematicData data(model);
  forwardKinematics(model, data, s.base, s.q);
  const double right_error =
      (framePose(data, ik.soleFrame(Side::Right)).translation() -
       t.sole_pose_world[index(Side::Right)].translation()).norm();
  EXPECT_NEAR(r.sole_position_error_m[index(Side::Right)], right_error, 1e-9);
  // Got closer: straightening the knee alone gains about 4.5 cm (hip-ankle distance
  // 0.654 m at half-sitting, 0.699 m straight); in contact the pelvis comes down too.
  EXPECT_LT(right_error, initial_error - (in_contact ? 0.1 : 0.03));
  // ...but both feet cannot be met (the solver said so: not converged above).
  EXPECT_GT(right_error + r.sole_position_error_m[index(Side::Left)], 0.01);
  std::printf("unreachable: right %.4f left %.4f com %.4f knee %.4f cost %.5f\n", right_error,
              r.sole_position_error_m[0], r.com_error_m, s.q[model.jointIndex("R_KNEE_P")], r.cost);
  // The right leg is (nearly) straight: the knee went to the bottom of its range.
  EXPECT_LT(s.q[model.jointIndex("R_KNEE_P")], 0.2);
  if (!in_contact) {
    // A swing foot weighs 1/100 of the COM and 1/10^4 of the stance foot: they give way
    // by about 1/100 of the ~0.35 m the stretched leg lacks.
    EXPECT_GT(right_error, 0.3);
    EXPECT_LT(r.com_error_m, 0.01);
    EXPECT_LT(r.sole_position_error_m[index(Side::Left)], 1e-3);
  }
}

INSTANTIATE_TEST_SUITE_P(WholeBodyIk, UnreachableFoot, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& param) {
                           return param.param ? std::string("InContact") : std::string("InSwing");
                         });

// The knee straight at its limit (near-singular leg Jacobian) to a bent target, and back
// to a target that needs the knee exactly at its limit: converges, no blow-up.
TEST(WholeBodyIk, StraightKneeDoesNotBlowUp) {
  WholeBodyIkConfig config;
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  const Eigen::VectorXd budget = tickBudget(config);
  const KinematicModel& model = hrp4().model;
  const int knee = model.jointIndex("L_KNEE_P");
  const int hip = model.jointIndex("L_HIP_P");
  const int ankle = model.jointIndex("L_ANKLE_P");

  Eigen::VectorXd q_straight = ik.halfSitting();
  q_straight[knee] = ik.lowerLimit()[knee];
  q_straight[hip] = -0.1;
  q_straight[ankle] = 0.1 - q_straight[knee];
  const Eigen::Isometry3d base_goal = farBase(-0.8);
  const WholeBodyIkTargets straight = targetsFrom(ik, base_goal, q_straight);
  const WholeBodyIkTargets bent = targetsFrom(ik, base_goal, ik.halfSitting());

  for (const auto* goal : {&bent, &straight}) {
    Eigen::Isometry3d base = base_goal;
    Eigen::VectorXd q = goal == &bent ? q_straight : ik.halfSitting();
    WholeBodyIkResult r;
    int ticks = 0;
    for (; ticks < 200 && !r.converged(); ++ticks) {
      const Eigen::VectorXd q_before = q;
      r = ik.solve(*goal, base, q);
      ASSERT_TRUE(q.allFinite());
      expectWithinLimits(ik, q);
      expectWithinBudget(q_before, q, budget);
    }
    EXPECT_TRUE(r.converged()) << (goal == &bent ? "bent" : "straight");
    const Errors e = measure(ik, *goal, base, q);
    EXPECT_LT(std::max({e.foot_pos, e.foot_rot, e.com}), 1e-6);
  }
}

// Walking-like motion at 200 Hz: COM 5 cm sideways over 1 s, then the right foot (now
// in swing) lifts 5 cm and comes back over 1 s. Tracked within 1e-6 every tick, each
// joint moving smoothly (no jump), torso and pelvis kept upright.
TEST(WholeBodyIk, TracksWalkingLikeMotionSmoothly) {
  WholeBodyIkConfig config;
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  const Eigen::VectorXd budget = tickBudget(config);
  Standing s = halfSittingStance(ik, 0.9);
  // Settle the upright torso/pelvis compromise first (the targets do not move).
  for (int k = 0; k < 200; ++k) ik.solve(s.targets, s.base, s.q);

  const Eigen::Matrix3d R_yaw = s.targets.torso_orientation_world;
  const Eigen::Vector3d left = R_yaw * Eigen::Vector3d::UnitY();
  Eigen::VectorXd q_prev = s.q;
  Eigen::VectorXd dq_prev = Eigen::VectorXd::Zero(s.q.size());
  double max_dq = 0.0;
  double max_ddq = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double time = 0.005 * (k + 1);
    WholeBodyIkTargets t = s.targets;
    const double shift = time < 1.0 ? 0.5 - 0.5 * std::cos(M_PI * time) : 1.0;
    t.com_pos_world += 0.05 * shift * left;
    if (time > 1.0) {
      const double lift = 0.5 - 0.5 * std::cos(2.0 * M_PI * (time - 1.0));
      t.sole_pose_world[index(Side::Right)].translation().z() += 0.05 * lift;
      t.in_contact[index(Side::Right)] = false;
    }
    const WholeBodyIkResult r = ik.solve(t, s.base, s.q);
    ASSERT_TRUE(r.converged()) << "tick " << k;
    const Errors e = measure(ik, t, s.base, s.q);
    ASSERT_LT(std::max({e.foot_pos, e.foot_rot, e.com}), 1e-6) << "tick " << k;
    EXPECT_LT(r.torso_orientation_error_rad, 0.03);
    EXPECT_LT(r.pelvis_orientation_error_rad, 0.03);
    expectWithinBudget(q_prev, s.q, budget);
    EXPECT_EQ(r.flags & kIkVelocityLimitActive, 0u) << "tick " << k;  // never saturated
    const Eigen::VectorXd dq = s.q - q_prev;
    max_dq = std::max(max_dq, dq.lpNorm<Eigen::Infinity>());
    if (k > 0) max_ddq = std::max(max_ddq, (dq - dq_prev).lpNorm<Eigen::Infinity>());
    dq_prev = dq;
    q_prev = s.q;
  }
  // No jump: every joint moves well within its budget (the knee's is 13 mrad per tick)
  // and its rate changes by less than 1 mrad from one tick to the next (the targets'
  // peak acceleration, about 1 m/s^2 on the swing foot, maps to a few 1e-4 rad).
  std::printf("walking: max |dq| %.3g rad, max |ddq| %.3g rad per tick\n", max_dq, max_ddq);
  EXPECT_LT(max_dq, 1e-2);
  EXPECT_LT(max_ddq, 1e-3);
}

// Posture regularisation acts in the null space of the feet and the COM: arms started
// away from half-sitting return to it (or to a given posture) while the feet and the COM
// stay exact.
TEST(WholeBodyIk, PostureIsRegularisedInTheNullSpace) {
  WholeBodyIkConfig config;
  config.limit_joint_velocity = false;
  config.max_iterations = 10;
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, config);
  const KinematicModel& model = hrp4().model;
  const Standing s = halfSittingStance(ik, 1.7);
  const int elbow = model.jointIndex("R_ELBOW_P");
  const int shoulder = model.jointIndex("L_SHOULDER_P");

  Eigen::Isometry3d base = s.base;
  Eigen::VectorXd q = s.q;
  q[elbow] -= 0.4;
  q[shoulder] += 0.3;
  for (int k = 0; k < 20; ++k) ik.solve(s.targets, base, q);
  Errors e = measure(ik, s.targets, base, q);
  EXPECT_LT(std::max({e.foot_pos, e.foot_rot, e.com}), 1e-6);
  EXPECT_NEAR(q[elbow], ik.halfSitting()[elbow], 1e-4);
  EXPECT_NEAR(q[shoulder], ik.halfSitting()[shoulder], 1e-4);

  Eigen::VectorXd posture = ik.halfSitting();
  posture[elbow] = -1.0;
  WholeBodyIkTargets t = s.targets;
  t.posture = &posture;
  for (int k = 0; k < 20; ++k) ik.solve(t, base, q);
  e = measure(ik, t, base, q);
  EXPECT_LT(std::max({e.foot_pos, e.foot_rot, e.com}), 1e-6);
  EXPECT_NEAR(q[elbow], -1.0, 1e-4);
}

// A warm start outside the limits is projected (and flagged); the output is inside.
TEST(WholeBodyIk, InputOutsideLimitsIsProjected) {
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, {});
  Standing s = halfSittingStance(ik, 0.0);
  const int knee = hrp4().model.jointIndex("R_KNEE_P");
  s.q[knee] = ik.lowerLimit()[knee] - 0.05;
  const WholeBodyIkResult r = ik.solve(s.targets, s.base, s.q);
  EXPECT_NE(r.flags & kIkInputClamped, 0u);
  expectWithinLimits(ik, s.q);
}

// The contact/swing weights set who gives way: a swing foot far out of reach sideways
// barely moves the stance foot and the COM with the default weights, much more when the
// swing foot is weighted like a contact.
TEST(WholeBodyIk, SwingWeightsDecideWhoGivesWay) {
  auto run = [](const WholeBodyIkConfig& config) {
    WholeBodyIk ik;
    ik.init(hrp4().model, hrp4().robot, config);
    Standing s = halfSittingStance(ik, -1.2);
    WholeBodyIkTargets t = s.targets;
    const Eigen::Vector3d right = t.torso_orientation_world * -Eigen::Vector3d::UnitY();
    t.sole_pose_world[index(Side::Right)].translation() += 0.6 * right;
    t.in_contact[index(Side::Right)] = false;
    WholeBodyIkResult r;
    for (int k = 0; k < 400; ++k) r = ik.solve(t, s.base, s.q);
    EXPECT_FALSE(r.converged());
    return r;
  };
  const WholeBodyIkResult yielding = run(WholeBodyIkConfig{});
  WholeBodyIkConfig equal;
  equal.foot_position_weight_swing = equal.foot_position_weight_contact;
  equal.foot_orientation_weight_swing = equal.foot_orientation_weight_contact;
  const WholeBodyIkResult pulling = run(equal);
  const double stance_yielding = yielding.sole_position_error_m[index(Side::Left)] + yielding.com_error_m;
  const double stance_pulling = pulling.sole_position_error_m[index(Side::Left)] + pulling.com_error_m;
  EXPECT_LT(stance_yielding, 0.1 * stance_pulling);
  EXPECT_LT(stance_yielding, 5e-3);
  EXPECT_LT(pulling.sole_position_error_m[index(Side::Right)],
            yielding.sole_position_error_m[index(Side::Right)]);
}

// Legs at random (upper body at half-sitting, so that the torso target agrees with the
// pelvis target and the posture: the closed form applies), pelvis yawed and tilted.
struct LegTarget {
  Eigen::Isometry3d base;
  Eigen::VectorXd q;
  WholeBodyIkTargets targets;
};

LegTarget randomLegTarget(const WholeBodyIk& ik, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const RobotDescription& robot = hrp4().robot;
  LegTarget g;
  g.base = farBase(M_PI * u(rng));
  g.base.linear() = g.base.linear() *
                    Eigen::AngleAxisd(0.05 * u(rng), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                    Eigen::AngleAxisd(0.1 * u(rng), Eigen::Vector3d::UnitY()).toRotationMatrix();
  g.q = ik.halfSitting();
  for (const auto& leg : robot.leg_joints)
    for (const std::string& name : leg) g.q[hrp4().model.jointIndex(name)] += 0.2 * u(rng);
  g.q = g.q.cwiseMax(ik.lowerLimit()).cwiseMin(ik.upperLimit());
  g.targets = targetsFrom(ik, g.base, g.q);
  return g;
}

// The fast path's answer is the numerical solver's, to 1e-6 rad, on random reachable
// targets; both are the configuration the targets came from.
TEST(WholeBodyIk, ClosedFormLegsAgreeWithTheNumericalSolve) {
  WholeBodyIkConfig fast_config;
  fast_config.limit_joint_velocity = false;
  // At the default 1e-6 m COM tolerance the pelvis may sit 1e-6 m off, i.e. the legs a few
  // 1e-6 rad: compare the two methods, not their stopping rules.
  fast_config.position_tolerance_m = 1e-10;
  fast_config.orientation_tolerance_rad = 1e-10;
  fast_config.closed_form_max_iterations = 20;  // from 2 cm away, not one tick
  WholeBodyIkConfig numeric_config = fast_config;
  numeric_config.closed_form_legs = false;
  numeric_config.max_iterations = 50;
  numeric_config.step_tolerance = 1e-9;  // run the low-priority tasks to convergence too
  WholeBodyIk fast, numeric;
  fast.init(hrp4().model, hrp4().robot, fast_config);
  numeric.init(hrp4().model, hrp4().robot, numeric_config);
  ASSERT_TRUE(fast.closedFormLegs()) << fast.closedFormUnavailableReason();
  ASSERT_FALSE(numeric.closedFormLegs());
  std::mt19937 rng(41);
  double worst_q = 0.0, worst_base = 0.0, worst_truth = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    const LegTarget g = randomLegTarget(fast, rng);
    Eigen::Isometry3d start = g.base;
    start.translation() += Eigen::Vector3d(0.02, -0.01, 0.01);
    Eigen::Isometry3d base_fast = start, base_numeric = start;
    Eigen::VectorXd q_fast = fast.halfSitting(), q_numeric = fast.halfSitting();
    const WholeBodyIkResult rf = fast.solve(g.targets, base_fast, q_fast);
    ASSERT_TRUE(rf.converged()) << trial;
    ASSERT_TRUE(rf.flags & kIkClosedForm) << "trial " << trial << " flags " << rf.flags;
    EXPECT_EQ(rf.factorizations, 0);
    WholeBodyIkResult rn;
    for (int k = 0; k < 5; ++k) rn = numeric.solve(g.targets, base_numeric, q_numeric);
    ASSERT_TRUE(rn.converged()) << trial;
    ASSERT_FALSE(rn.flags & kIkClosedForm);
    worst_q = std::max(worst_q, (q_fast - q_numeric).lpNorm<Eigen::Infinity>());
    worst_base = std::max(worst_base, (base_fast.matrix() - base_numeric.matrix()).cwiseAbs().maxCoeff());
    worst_truth = std::max(worst_truth, (q_fast - g.q).lpNorm<Eigen::Infinity>());
    const Errors e = measure(fast, g.targets, base_fast, q_fast);
    EXPECT_LT(e.foot_pos, 1e-9);
    EXPECT_LT(e.foot_rot, 1e-9);
    EXPECT_LT(e.com, 1e-10);
    EXPECT_NEAR(rf.com_error_m, e.com, 1e-12);
  }
  std::printf("closed form vs numerical: |dq| %.2g rad, |d base| %.2g; vs truth %.2g rad\n", worst_q,
              worst_base, worst_truth);
  EXPECT_LT(worst_q, 1e-6);
  EXPECT_LT(worst_base, 1e-6);
  EXPECT_LT(worst_truth, 1e-6);
}

// Where the closed form does not give the weighted optimum it is not used, and the
// numerical path answers.
// A smooth walk-like motion at 200 Hz for the closed-form path: the COM sways and moves
// on, the swing foot goes forward and up turning a little, the stance sole turns back and
// forth by a few mrad with a jitter of +-jitter_rad about two axes from one tick to the
// next (as the admittance turns it on gravel). Returns the share of ticks (after the
// first ten) that took no Newton step; every tick must converge on the closed form.
double shareWithoutNewtonStep(double jitter_rad) {
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, WholeBodyIkConfig{});
  EXPECT_TRUE(ik.closedFormLegs());
  Eigen::Isometry3d base = farBase(0.4);
  Eigen::VectorXd q = ik.halfSitting();
  const WholeBodyIkTargets start = targetsFrom(ik, base, q);
  const Eigen::Matrix3d R_yaw = base.linear();
  const Eigen::Vector3d forward = R_yaw * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d left = R_yaw * Eigen::Vector3d::UnitY();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  int ticks = 0;
  int no_step = 0;
  double max_com_error = 0.0;
  for (int k = 0; k < 600; ++k) {
    const double time = 0.005 * k;
    WholeBodyIkTargets t = start;
    t.com_pos_world += 0.03 * std::sin(2.0 * time) * left + 0.02 * time * forward;
    const double swing = 0.5 - 0.5 * std::cos(M_PI * std::min(time, 2.0));
    Eigen::Isometry3d& right = t.sole_pose_world[index(Side::Right)];
    right.translation() += 0.1 * swing * forward + 0.04 * std::sin(M_PI * swing) * Eigen::Vector3d::UnitZ();
    right.linear() = Eigen::AngleAxisd(0.05 * swing, Eigen::Vector3d::UnitY()).toRotationMatrix() * right.linear();
    t.in_contact[index(Side::Right)] = false;
    Eigen::Isometry3d& stance = t.sole_pose_world[index(Side::Left)];
    stance.linear() = Eigen::AngleAxisd(0.01 * std::sin(5.0 * time), forward).toRotationMatrix() *
                      Eigen::AngleAxisd(0.01 * std::sin(3.0 * time), left).toRotationMatrix() *
                      Eigen::AngleAxisd(jitter_rad * jitter(rng), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(jitter_rad * jitter(rng), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                      stance.linear();
    const WholeBodyIkResult r = ik.solve(t, base, q);
    EXPECT_TRUE(r.converged()) << "tick " << k;
    EXPECT_TRUE(r.flags & kIkClosedForm) << "tick " << k;
    max_com_error = std::max(max_com_error, measure(ik, t, base, q).com);
    if (k < 10) continue;  // the first ticks learn dc/dp
    ++ticks;
    no_step += r.iterations == 0 ? 1 : 0;
  }
  EXPECT_LT(max_com_error, 1e-6);
  const double share = static_cast<double>(no_step) / ticks;
  std::printf("jitter %.1g rad: ticks without a Newton step %.2f, max COM error %.2g m\n", jitter_rad,
              share, max_com_error);
  return share;
}

// The closed-form path's first guess predicts the pelvis from the last solve and the
// targets' moves (COM, sole positions and orientations, pelvis orientation): along a
// smooth walk most ticks then need no Newton step, i.e. one evaluation of the legs. Each
// part of the guess matters. Small jitter (0.3 mrad): 0.99 of the ticks; 0.04 without
// the sole-turn terms, 0.00 without the carried higher-order remainder. Large jitter
// (2 mrad): 0.94; 0.31 without learning the turn terms along large turns.
TEST(WholeBodyIk, ClosedFormFirstGuessNeedsNoNewtonStepAlongASmoothWalk) {
  EXPECT_GT(shareWithoutNewtonStep(3e-4), 0.7);
  EXPECT_GT(shareWithoutNewtonStep(2e-3), 0.7);
}

TEST(WholeBodyIk, ClosedFormLegsOnlyWhereTheyApply) {
  {
    WholeBodyIkConfig c;
    c.leg_posture_weight = 1e-3;
    WholeBodyIk ik;
    ik.init(hrp4().model, hrp4().robot, c);
    EXPECT_FALSE(ik.closedFormLegs());
    EXPECT_NE(ik.closedFormUnavailableReason().find("leg_posture_weight"), std::string::npos);
  }
  {
    // A hip whose axes do not meet: no closed form for that leg, the numerical solve walks it.
    std::string urdf = test::readFile(hrp4().robot.urdf_path);
    const std::string from = "<joint name=\"R_HIP_R\" type=\"revolute\">";
    const size_t at = urdf.find(from);
    ASSERT_NE(at, std::string::npos);
    const size_t origin = urdf.find("<origin xyz=\"0 0 0\"", at);
    ASSERT_NE(origin, std::string::npos);
    urdf.replace(origin, std::string("<origin xyz=\"0 0 0\"").size(), "<origin xyz=\"0.02 0 0\"");
    const KinematicModel offset_hip = KinematicModel::fromUrdfString(urdf, hrp4().robot.base_link);
    WholeBodyIk ik;
    ik.init(offset_hip, hrp4().robot, WholeBodyIkConfig{});
    EXPECT_FALSE(ik.closedFormLegs());
    EXPECT_NE(ik.closedFormUnavailableReason().find("right leg"), std::string::npos)
        << ik.closedFormUnavailableReason();
    std::printf("offset hip: %s\n", ik.closedFormUnavailableReason().c_str());
  }
  WholeBodyIk ik;
  ik.init(hrp4().model, hrp4().robot, WholeBodyIkConfig{});
  ASSERT_TRUE(ik.closedFormLegs());
  EXPECT_TRUE(ik.closedFormUnavailableReason().empty());
  std::mt19937 rng(43);
  const LegTarget g = randomLegTarget(ik, rng);
  {
    // An upright torso against the chest's 8 degree half-sitting pitch: the weights decide.
    WholeBodyIkTargets t = g.targets;
    t.torso_orientation_world = t.pelvis_orientation_world;
    Eigen::Isometry3d base = g.base;
    Eigen::VectorXd q = g.q;
    WholeBodyIkResult r;
    for (int k = 0; k < 40; ++k) r = ik.solve(t, base, q);
    EXPECT_TRUE(r.converged());
    EXPECT_FALSE(r.flags & kIkClosedForm);
    EXPECT_GT(r.posture_error_rms_rad, 1e-4);  // the chest gave way a little
  }
  {
    // A target beyond one tick's velocity budget: the numerical path spends the budget.
    Eigen::Isometry3d base = g.base;
    Eigen::VectorXd q = ik.halfSitting();
    const WholeBodyIkResult r = ik.solve(g.targets, base, q);
    EXPECT_FALSE(r.flags & kIkClosedForm);
    EXPECT_TRUE(r.flags & kIkVelocityLimitActive);
    expectWithinBudget(ik.halfSitting(), q, tickBudget(ik.config()));
    // Tick after tick it gets there, and the fast path takes over once within reach.
    WholeBodyIkResult last;
    bool closed = false;
    for (int k = 0; k < 60 && !closed; ++k) {
      const Eigen::VectorXd before = q;
      last = ik.solve(g.targets, base, q);
      expectWithinBudget(before, q, tickBudget(ik.config()));
      closed = (last.flags & kIkClosedForm) != 0;
    }
    EXPECT_TRUE(closed);
    EXPECT_TRUE(last.converged());
  }
}

}  // namespace
}  // namespace softwalk
