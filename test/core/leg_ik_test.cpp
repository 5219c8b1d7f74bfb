// Closed-form leg IK: exact round trips through the model's own forward kinematics (HRP-4
// both legs, random angles within the limits, bases far from the origin and rotated),
// agreement with the numerical whole-body solver, unreachable targets, the knee branch,
// and the chain analysis on modified HRP-4 chains and on the Unitree G1. Errors are
// measured by forwardKinematics(), never read back from the solver.
#include "softwalk/leg_ik.hpp"

#include "hrp4_model.hpp"

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/whole_body_ik.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace softwalk {
namespace {

using test::hrp4;
using test::readFile;

// A leg: joint indices hip -> ankle and the sole frame, resolved from names.
struct Leg {
  std::array<int, 6> joints{};
  int sole = -1;
};

Leg legOf(const KinematicModel& model, const std::vector<std::string>& joints,
          const std::string& sole) {
  Leg leg;
  EXPECT_EQ(joints.size(), 6u);
  for (size_t k = 0; k < 6 && k < joints.size(); ++k) leg.joints[k] = model.jointIndex(joints[k]);
  leg.sole = model.frameIndex(sole);
  return leg;
}

Leg hrp4Leg(Side side) {
  return legOf(hrp4().model, hrp4().robot.leg_joints[static_cast<size_t>(index(side))],
               hrp4().robot.sole_frames[side]);
}

double rotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

Eigen::Isometry3d randomPose(std::mt19937& rng, double max_translation) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-max_translation, max_translation);
  Eigen::Quaterniond r(n(rng), n(rng), n(rng), n(rng));
  r.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = r.toRotationMatrix();
  X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return X;
}

// Sole pose in the base frame for leg angles q6 (other joints at zero: they do not move
// the sole), by the model's FK with the base at `base`, the result taken back to the base.
Eigen::Isometry3d soleInBase(const KinematicModel& model, const Leg& leg, const double* q6,
                             const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity()) {
  KinematicData data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.numJoints());
  for (size_t k = 0; k < 6; ++k) q[leg.joints[k]] = q6[k];
  EXPECT_TRUE(forwardKinematics(model, data, base, q));
  return base.inverse() * framePose(data, leg.sole);
}

struct RoundTrip {
  double q_err = 0.0;    // worst |q - q_truth| [rad]
  double pos_err = 0.0;  // worst sole position error of FK(q) [m]
  double rot_err = 0.0;  // worst sole orientation error of FK(q) [rad]
  double cos_sin_err = 0.0;  // worst |cos_sin_out - (cos q, sin q)|
  int solved = 0;
};

// Random leg angles within the limits (continuous joints within +-pi), the knee bent by at
// least min_bend from straight; FK with a random base (every other trial; identity else);
// solve with q_near = truth + noise (+-noise rad, the knee's below min_bend).
RoundTrip roundTrip(const KinematicModel& model, const Leg& leg, const LegIk& ik, int trials,
                    std::mt19937& rng, double min_bend = 0.05, double noise = 0.1) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-noise, noise);
  RoundTrip r;
  for (int trial = 0; trial < trials; ++trial) {
    std::array<double, 6> truth{};
    for (size_t k = 0; k < 6; ++k) {
      const double lo = std::max(model.jointLower()[leg.joints[k]], -M_PI);
      const double hi = std::min(model.jointUpper()[leg.joints[k]], M_PI);
      do {
        truth[k] = lo + (hi - lo) * unit(rng);
      } while (k == 3 && std::abs(std::remainder(truth[k] - ik.kneeStraightAngle(), 2.0 * M_PI)) < min_bend);
    }
    const Eigen::Isometry3d base = trial % 2 == 0 ? Eigen::Isometry3d::Identity() : randomPose(rng, 100.0);
    const Eigen::Isometry3d target = soleInBase(model, leg, truth.data(), base);
    std::array<double, 6> q_near{};
    // The knee's noise stays below min_bend: q_near is to keep the knee's branch.
    for (size_t k = 0; k < 6; ++k)
      q_near[k] = truth[k] + (k == 3 ? 0.8 * min_bend / noise : 1.0) * jitter(rng);
    std::array<double, 6> q{};
    std::array<double, 12> cos_sin{};
    const LegIkStatus status = ik.solve(target, q_near.data(), q.data(), cos_sin.data());
    EXPECT_EQ(status, LegIkStatus::Ok) << "trial " << trial;
    if (status != LegIkStatus::Ok) continue;
    ++r.solved;
    for (size_t k = 0; k < 6; ++k) {
      r.q_err = std::max(r.q_err, std::abs(q[k] - truth[k]));
      r.cos_sin_err = std::max({r.cos_sin_err, std::abs(cos_sin[2 * k] - std::cos(q[k])),
                                std::abs(cos_sin[2 * k + 1] - std::sin(q[k]))});
    }
    const Eigen::Isometry3d reached = soleInBase(model, leg, q.data(), base);
    r.pos_err = std::max(r.pos_err, (reached.translation() - target.translation()).norm());
    r.rot_err = std::max(r.rot_err, rotationAngle(reached.linear() * target.linear().transpose()));
  }
  return r;
}

TEST(LegIk, Hrp4LegsAreApplicableWithTheirGeometry) {
  for (Side side : kSides) {
    LegIk ik;
    std::string why = "stale";
    const Leg leg = hrp4Leg(side);
    ASSERT_TRUE(ik.init(hrp4().model, leg.joints, leg.sole, &why)) << toString(side) << ": " << why;
    EXPECT_TRUE(ik.applicable());
    EXPECT_TRUE(why.empty());
    // From the URDF by hand: H at the hip yaw origin, A 0.055 + 0.038 m above the sole,
    // straight knee at 0 and |H - A| from sqrt(0.01905^2 + 0.019...) (bent double) to
    // sqrt(0.01905^2 + (0.358 + 0.341151)^2) (straight).
    const double y = side == Side::Left ? 0.0875 : -0.0875;
    EXPECT_LT((ik.hipPointInBase() - Eigen::Vector3d(0.0, y, 0.0)).norm(), 1e-15);
    EXPECT_LT((ik.anklePointInSole() - Eigen::Vector3d(0.0, 0.0, 0.093)).norm(), 1e-15);
    EXPECT_NEAR(ik.kneeStraightAngle(), 0.0, 1e-15);
    EXPECT_NEAR(ik.maxHipAnkleDistance(), std::hypot(0.01905, 0.358 + 0.341151), 1e-15);
    EXPECT_NEAR(ik.minHipAnkleDistance(), std::hypot(0.01905, 0.358 - 0.341151), 1e-12);
  }
}

// 2000 random configurations within the limits, both legs: the truth back to 1e-9 rad and
// the sole to 1e-10 m / 1e-10 rad.
TEST(LegIk, RoundTripsHrp4WithinTheJointLimits) {
  std::mt19937 rng(2024);
  for (Side side : kSides) {
    LegIk ik;
    std::string why;
    const Leg leg = hrp4Leg(side);
    ASSERT_TRUE(ik.init(hrp4().model, leg.joints, leg.sole, &why)) << why;
    const RoundTrip r = roundTrip(hrp4().model, leg, ik, 2000, rng);
    std::printf("HRP-4 %s leg round trip: %d solved, worst q %.3g rad, sole %.3g m %.3g rad\n",
                toString(side), r.solved, r.q_err, r.pos_err, r.rot_err);
    EXPECT_EQ(r.solved, 2000);
    EXPECT_LT(r.q_err, 1e-9);
    EXPECT_LT(r.pos_err, 1e-10);
    EXPECT_LT(r.rot_err, 1e-10);
    // The cos and sin handed out are those of the angles handed out.
    EXPECT_LT(r.cos_sin_err, 1e-14);
  }
}

// The numerical whole-body solver on stance targets from known configurations (pelvis
// orientation and COM of that configuration, upper body at half-sitting), iterated to
// convergence from half-sitting; LegIk on the soles seen from the base it ends at gives
// its leg angles to 1e-6 rad.
TEST(LegIk, AgreesWithTheWholeBodySolver) {
  const KinematicModel& model = hrp4().model;
  WholeBodyIkConfig config;
  config.limit_joint_velocity = false;
  WholeBodyIk wbik;
  wbik.init(model, hrp4().robot, config);
  std::array<LegIk, 2> leg_ik;
  std::array<Leg, 2> legs;
  for (Side side : kSides) {
    const auto s = static_cast<size_t>(index(side));
    legs[s] = hrp4Leg(side);
    ASSERT_TRUE(leg_ik[s].init(model, legs[s].joints, legs[s].sole, nullptr));
  }
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  KinematicData data(model);
  double worst = 0.0;
  double worst_truth = 0.0;
  int worst_calls = 0;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Isometry3d base_goal = Eigen::Isometry3d::Identity();
    base_goal.translation() = Eigen::Vector3d(71.3, -68.2, 0.74) + 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    base_goal.linear() = (Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(0.1 * u(rng), Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(0.1 * u(rng), Eigen::Vector3d::UnitX()))
                             .toRotationMatrix();
    Eigen::VectorXd q_goal = wbik.halfSitting();
    for (const Leg& leg : legs)
      for (int j : leg.joints)
        q_goal[j] = std::clamp(q_goal[j] + 0.25 * u(rng), wbik.lowerLimit()[j] + 0.02,
                               wbik.upperLimit()[j] - 0.02);
    ASSERT_TRUE(forwardKinematics(model, data, base_goal, q_goal));
    WholeBodyIkTargets targets;
    for (Side side : kSides)
      targets.sole_pose_world[static_cast<size_t>(index(side))] = framePose(data, wbik.soleFrame(side));
    targets.com_pos_world = centerOfMass(data);
    targets.torso_orientation_world = framePose(data, wbik.torsoFrame()).linear();
    targets.pelvis_orientation_world = base_goal.linear();

    Eigen::Isometry3d base = base_goal;
    base.translation() += Eigen::Vector3d(0.03, -0.02, 0.02);
    Eigen::VectorXd q = wbik.halfSitting();
    int calls = 0;
    WholeBodyIkResult r;
    for (; calls < 40; ++calls) {
      r = wbik.solve(targets, base, q);
      if (r.converged() && r.iterations == 0) break;  // nothing left to move
    }
    ASSERT_TRUE(r.converged()) << "trial " << trial;
    worst_calls = std::max(worst_calls, calls + 1);

    for (Side side : kSides) {
      const auto s = static_cast<size_t>(index(side));
      const Eigen::Isometry3d sole_in_base = base.inverse() * targets.sole_pose_world[s];
      std::array<double, 6> q_near{};
      for (size_t k = 0; k < 6; ++k) q_near[k] = wbik.halfSitting()[legs[s].joints[k]];
      std::array<double, 6> q_closed{};
      ASSERT_EQ(leg_ik[s].solve(sole_in_base, q_near.data(), q_closed.data()), LegIkStatus::Ok);
      for (size_t k = 0; k < 6; ++k) {
        const int j = legs[s].joints[k];
        worst = std::max(worst, std::abs(q_closed[k] - q[j]));
        worst_truth = std::max(worst_truth, std::abs(q_closed[k] - q_goal[j]));
      }
    }
  }
  std::printf("agreement with WholeBodyIk: worst %.3g rad (with the known configuration %.3g rad), "
              "at most %d solve() calls\n", worst, worst_truth, worst_calls);
  EXPECT_LT(worst, 1e-6);
}

TEST(LegIk, UnreachableTargetsLeaveTheOutputUntouched) {
  const Leg leg = hrp4Leg(Side::Right);
  LegIk ik;
  ASSERT_TRUE(ik.init(hrp4().model, leg.joints, leg.sole, nullptr));
  const std::array<double, 6> q_near{0.0, 0.0, -0.4, 0.8, -0.4, 0.0};
  const std::array<double, 6> sentinel{1.0, 2.0, 3.0, 4.0, 5.0, 6.0};
  std::array<double, 6> q_out = sentinel;

  // Foot 1 m below the hip: beyond the straight leg (0.70 m).
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = ik.hipPointInBase() - Eigen::Vector3d(0.0, 0.0, 1.0);
  EXPECT_EQ(ik.solve(target, q_near.data(), q_out.data()), LegIkStatus::Unreachable);
  EXPECT_EQ(q_out, sentinel);

  // Ankle point on the hip point: closer than the folded knee allows (0.026 m).
  target.translation() = ik.hipPointInBase() - ik.anklePointInSole();
  EXPECT_EQ(ik.solve(target, q_near.data(), q_out.data()), LegIkStatus::Unreachable);
  EXPECT_EQ(q_out, sentinel);

  // Reachable distance, but the hip along the foot's x axis: the ankle pitch and roll
  // cannot point the foot there with the knee's 19 mm offset along the pitch axis.
  target.linear() = Eigen::AngleAxisd(-M_PI / 2.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  target.translation() = ik.hipPointInBase() - target.linear() * (ik.anklePointInSole() +
                                                                  Eigen::Vector3d(0.5, 0.0, 0.0));
  EXPECT_EQ(ik.solve(target, q_near.data(), q_out.data()), LegIkStatus::Unreachable);
  EXPECT_EQ(q_out, sentinel);

  // Invalid input and no analysis.
  target = Eigen::Isometry3d::Identity();
  target.translation() = ik.hipPointInBase() - Eigen::Vector3d(0.0, 0.0, 0.6);
  std::array<double, 6> bad_near = q_near;
  bad_near[2] = std::nan("");
  EXPECT_EQ(ik.solve(target, bad_near.data(), q_out.data()), LegIkStatus::InvalidInput);
  EXPECT_EQ(ik.solve(target, nullptr, q_out.data()), LegIkStatus::InvalidInput);
  Eigen::Isometry3d bad_target = target;
  bad_target.translation().x() = INFINITY;
  EXPECT_EQ(ik.solve(bad_target, q_near.data(), q_out.data()), LegIkStatus::InvalidInput);
  EXPECT_EQ(LegIk().solve(target, q_near.data(), q_out.data()), LegIkStatus::NotApplicable);
  EXPECT_EQ(q_out, sentinel);
  // The same target is reachable.
  EXPECT_EQ(ik.solve(target, q_near.data(), q_out.data()), LegIkStatus::Ok);
}

// The knee branch follows q_near: bent the other way (outside HRP-4's knee limits, which
// solve() does not check) gives the mirror knee angle about straight, another hip and
// ankle, and the same sole pose.
TEST(LegIk, KneeBranchFollowsQNear) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Side side : kSides) {
    const Leg leg = hrp4Leg(side);
    LegIk ik;
    ASSERT_TRUE(ik.init(hrp4().model, leg.joints, leg.sole, nullptr));
    for (int trial = 0; trial < 100; ++trial) {
      const std::array<double, 6> truth{0.3 * u(rng), 0.2 * u(rng), -0.4 + 0.4 * u(rng),
                                        0.9 + 0.7 * u(rng), -0.4 + 0.3 * u(rng), 0.2 * u(rng)};
      const Eigen::Isometry3d target = soleInBase(hrp4().model, leg, truth.data());
      std::array<double, 6> q{};
      ASSERT_EQ(ik.solve(target, truth.data(), q.data()), LegIkStatus::Ok);
      EXPECT_NEAR(q[3], truth[3], 1e-9);

      std::array<double, 6> other_near = truth;
      other_near[3] = -truth[3];
      std::array<double, 6> q_other{};
      ASSERT_EQ(ik.solve(target, other_near.data(), q_other.data()), LegIkStatus::Ok);
      EXPECT_NEAR(q_other[3], 2.0 * ik.kneeStraightAngle() - truth[3], 1e-9);
      EXPECT_GT(std::abs(q_other[2] - truth[2]) + std::abs(q_other[4] - truth[4]), 0.1);
      const Eigen::Isometry3d reached = soleInBase(hrp4().model, leg, q_other.data());
      EXPECT_LT((reached.translation() - target.translation()).norm(), 1e-10);
      EXPECT_LT(rotationAngle(reached.linear() * target.linear().transpose()), 1e-10);
    }
  }
}

// Each angle is taken modulo 2 pi nearest q_near.
TEST(LegIk, AnglesAreTakenNearQNear) {
  const Leg leg = hrp4Leg(Side::Left);
  LegIk ik;
  ASSERT_TRUE(ik.init(hrp4().model, leg.joints, leg.sole, nullptr));
  const std::array<double, 6> truth{0.2, 0.1, -0.5, 0.9, -0.3, -0.1};
  const Eigen::Isometry3d target = soleInBase(hrp4().model, leg, truth.data());
  std::array<double, 6> q_near = truth;
  for (size_t k = 0; k < 6; ++k) q_near[k] += (k % 2 == 0 ? 2.0 : -4.0) * M_PI;
  std::array<double, 6> q{};
  ASSERT_EQ(ik.solve(target, q_near.data(), q.data()), LegIkStatus::Ok);
  for (size_t k = 0; k < 6; ++k) EXPECT_NEAR(q[k], q_near[k], 1e-9) << k;
}

// One HRP-4 URDF edit; the model built from the edited text.
KinematicModel editedHrp4(const std::string& from, const std::string& to) {
  std::string xml = readFile(hrp4().robot.urdf_path);
  const size_t at = xml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) xml.replace(at, from.size(), to);
  return KinematicModel::fromUrdfString(xml, hrp4().robot.base_link);
}

// A revolute joint's URDF text from its name to its origin's attributes, as hrp4.urdf writes it.
std::string jointBlock(const std::string& name, const std::string& parent, const std::string& child,
                       const std::string& origin) {
  return "<joint name=\"" + name + "\" type=\"revolute\">\n    <parent link=\"" + parent +
         "\"/>\n    <child link=\"" + child + "\"/>\n    <origin " + origin + "/>";
}

std::string analyze(const KinematicModel& model, Side side, bool* ok = nullptr) {
  const RobotDescription& robot = hrp4().robot;
  const Leg leg = legOf(model, robot.leg_joints[static_cast<size_t>(index(side))], robot.sole_frames[side]);
  LegIk ik;
  std::string why;
  const bool applicable = ik.init(model, leg.joints, leg.sole, &why);
  if (ok != nullptr) *ok = applicable;
  EXPECT_EQ(applicable, ik.applicable());
  EXPECT_EQ(applicable, why.empty());
  return why;
}

// One edit of a joint's origin (or axis) in the HRP-4 URDF and what the analysis must say.
struct ChainEdit {
  const char* what;
  const char* joint;
  const char* parent;
  const char* child;
  const char* from;  // the attributes of the joint's <origin/> (up to the axis's, for an axis)
  const char* to;
  Side side;
  const char* expected;  // part of the reason
};

TEST(LegIk, AnalysisNamesTheFailedCondition) {
  const std::vector<ChainEdit> edits{
      {"R_HIP_R 2 cm forward: the pitch axis misses the yaw and roll axes' point", "R_HIP_R",
       "R_HIP_Y_LINK", "R_HIP_R_LINK", "xyz=\"0 0 0\" rpy=\"0 0 0\"", "xyz=\"0.02 0 0\" rpy=\"0 0 0\"",
       Side::Right,
       "no spherical hip: the axis of R_HIP_P passes 0.02 m from the point where the axes of "
       "R_HIP_Y and R_HIP_R meet"},
      {"R_HIP_R 2 cm outward: the roll axis misses the yaw axis", "R_HIP_R", "R_HIP_Y_LINK",
       "R_HIP_R_LINK", "xyz=\"0 0 0\" rpy=\"0 0 0\"", "xyz=\"0 -0.02 0\" rpy=\"0 0 0\"", Side::Right,
       "no spherical hip: the axes of R_HIP_Y and R_HIP_R do not intersect (0.02 m apart)"},
      {"R_HIP_R's axis turned onto the yaw axis", "R_HIP_R", "R_HIP_Y_LINK", "R_HIP_R_LINK",
       "xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n    <axis xyz=\"1 0 0\"", "xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 0 1\"",
       Side::Right, "hip axes of R_HIP_Y and R_HIP_R are parallel"},
      {"L_ANKLE_R 1 cm below L_ANKLE_P", "L_ANKLE_R", "L_ANKLE_P_LINK", "L_ANKLE_R_LINK",
       "xyz=\"0 0 0\" rpy=\"0 0 0\"", "xyz=\"0 0 -0.01\" rpy=\"0 0 0\"", Side::Left,
       "the ankle axes of L_ANKLE_P and L_ANKLE_R do not intersect (0.01 m apart)"},
      {"R_KNEE_P at the hip", "R_KNEE_P", "R_HIP_P_LINK", "R_KNEE_P_LINK",
       "xyz=\"0 0.01905 -0.358\" rpy=\"0 0 0\"", "xyz=\"0 0.01905 0\" rpy=\"0 0 0\"", Side::Right,
       "the knee axis of R_KNEE_P passes 0 m from the hip point"},
  };
  for (const ChainEdit& e : edits) {
    const KinematicModel model = editedHrp4(jointBlock(e.joint, e.parent, e.child, e.from),
                                            jointBlock(e.joint, e.parent, e.child, e.to));
    bool ok = true;
    const std::string why = analyze(model, e.side, &ok);
    std::printf("%s: %s\n", e.what, why.c_str());
    EXPECT_FALSE(ok) << e.what;
    EXPECT_NE(why.find(e.expected), std::string::npos) << e.what << ": " << why;
    EXPECT_TRUE(analyze(model, other(e.side)).empty()) << e.what;  // the other leg is untouched
  }
  // Joints not in chain order, a joint of the other leg, a bad index.
  {
    const KinematicModel& model = hrp4().model;
    Leg leg = hrp4Leg(Side::Right);
    std::swap(leg.joints[1], leg.joints[2]);
    LegIk ik;
    std::string why;
    EXPECT_FALSE(ik.init(model, leg.joints, leg.sole, &why));
    EXPECT_NE(why.find("has the actuated joints [R_HIP_Y, R_HIP_R, R_HIP_P, R_KNEE_P, R_ANKLE_P, "
                       "R_ANKLE_R], not the leg joints [R_HIP_Y, R_HIP_P, R_HIP_R"),
              std::string::npos) << why;
    leg = hrp4Leg(Side::Right);
    leg.sole = hrp4Leg(Side::Left).sole;
    EXPECT_FALSE(ik.init(model, leg.joints, leg.sole, &why));
    EXPECT_NE(why.find("from body to l_sole"), std::string::npos) << why;
    leg = hrp4Leg(Side::Right);
    leg.joints[4] = -1;
    EXPECT_FALSE(ik.init(model, leg.joints, leg.sole, &why));
    EXPECT_NE(why.find("leg joint 4 has index -1"), std::string::npos) << why;
    EXPECT_FALSE(ik.applicable());
  }
}

// The closed form needs neither the planar knee nor placements without rotation: a knee
// tilted out of the pitch plane with an offset, and a rotated foot, still round-trip.
TEST(LegIk, InvertsNonPlanarKneesAndRotatedPlacements) {
  std::string xml = readFile(hrp4().robot.urdf_path);
  const auto edit = [&xml](const std::string& from, const std::string& to) {
    const size_t at = xml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    xml.replace(at, from.size(), to);
  };
  edit(jointBlock("R_KNEE_P", "R_HIP_P_LINK", "R_KNEE_P_LINK", "xyz=\"0 0.01905 -0.358\" rpy=\"0 0 0\""),
       jointBlock("R_KNEE_P", "R_HIP_P_LINK", "R_KNEE_P_LINK", "xyz=\"0.03 0.01905 -0.358\" rpy=\"0.2 0 0.1\""));
  edit(jointBlock("R_ANKLE_P", "R_KNEE_P_LINK", "R_ANKLE_P_LINK", "xyz=\"0 0 -0.341151\" rpy=\"0 0 0\""),
       jointBlock("R_ANKLE_P", "R_KNEE_P_LINK", "R_ANKLE_P_LINK", "xyz=\"0.01 -0.02 -0.341151\" rpy=\"-0.1 0.3 0\""));
  edit("<origin xyz=\"0 0 -0.055\" rpy=\"0 0 0\"/>", "<origin xyz=\"0.02 0.01 -0.055\" rpy=\"0.1 -0.2 0.3\"/>");
  const KinematicModel model = KinematicModel::fromUrdfString(xml, hrp4().robot.base_link);
  const Leg leg = legOf(model, hrp4().robot.leg_joints[static_cast<size_t>(index(Side::Right))], "r_sole");
  LegIk ik;
  std::string why;
  ASSERT_TRUE(ik.init(model, leg.joints, leg.sole, &why)) << why;
  std::mt19937 rng(17);
  const RoundTrip r = roundTrip(model, leg, ik, 500, rng);
  std::printf("non-planar HRP-4 variant: worst q %.3g rad, sole %.3g m %.3g rad\n", r.q_err,
              r.pos_err, r.rot_err);
  EXPECT_EQ(r.solved, 500);
  EXPECT_LT(r.q_err, 1e-9);
  EXPECT_LT(r.cos_sin_err, 1e-14);
  EXPECT_LT(r.pos_err, 1e-10);
  EXPECT_LT(r.rot_err, 1e-10);
}

// The Unitree G1 (hip pitch, roll, yaw; tilted joint frames; no sole links, so the ankle
// roll link stands for the sole). The URDF is read from shared/robots (SOFTWALK_G1_URDF
// overrides the path). What the analysis says is reported, not asserted; if it claims a
// closed form, the round trip must hold.
TEST(LegIk, AnalysesTheUnitreeG1) {
  const char* env = std::getenv("SOFTWALK_G1_URDF");
  const std::string path = env != nullptr ? env : "/work/shared/robots/unitree_g1/g1_29dof.urdf";
  if (!std::ifstream(path).good()) GTEST_SKIP() << "no G1 URDF at " << path;
  const KinematicModel model = KinematicModel::fromUrdfFile(path, "pelvis");
  for (const std::string side : {"left", "right"}) {
    const Leg leg = legOf(model,
                          {side + "_hip_pitch_joint", side + "_hip_roll_joint", side + "_hip_yaw_joint",
                           side + "_knee_joint", side + "_ankle_pitch_joint", side + "_ankle_roll_joint"},
                          side + "_ankle_roll_link");
    ASSERT_GE(leg.sole, 0);
    for (int j : leg.joints) ASSERT_GE(j, 0);
    LegIk ik;
    std::string why;
    const bool applicable = ik.init(model, leg.joints, leg.sole, &why);
    std::printf("G1 %s leg: %s\n", side.c_str(), applicable ? "closed form applicable" : why.c_str());
    EXPECT_EQ(applicable, ik.applicable());
    EXPECT_EQ(applicable, why.empty());
    if (applicable) {
      std::mt19937 rng(3);
      const RoundTrip r = roundTrip(model, leg, ik, 500, rng);
      EXPECT_EQ(r.solved, 500);
      EXPECT_LT(r.q_err, 1e-9);
      EXPECT_LT(r.pos_err, 1e-10);
    }
  }
}

}  // namespace
}  // namespace softwalk
