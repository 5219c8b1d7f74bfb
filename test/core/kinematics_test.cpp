// Floating-base kinematics: Jacobians against finite differences of forward kinematics,
// COM against its definition, structural properties of FK, init-time validation.
#include "softwalk/kinematics.hpp"
#include "softwalk/robot_description.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>

namespace softwalk {
namespace {

const std::string kFixture = SOFTWALK_TEST_DATA_DIR "/kinematics/branchy_robot.urdf";
const std::string kHrp4 = SOFTWALK_CONFIG_DIR "/robots/hrp4/hrp4.urdf";

bool fileExists(const std::string& path) { return std::ifstream(path).good(); }

Eigen::Matrix3d rotationRpy(double r, double p, double y) {
  // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// A random joint configuration within limits (continuous joints in [-pi, pi]).
Eigen::VectorXd randomJoints(const KinematicModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.numJoints());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int j = 0; j < model.numJoints(); ++j) {
    const double lo = std::isfinite(model.jointLower()[j]) ? model.jointLower()[j] : -M_PI;
    const double hi = std::isfinite(model.jointUpper()[j]) ? model.jointUpper()[j] : M_PI;
    q[j] = lo + (hi - lo) * unit(rng);
  }
  return q;
}

// A base 100 m away from the world origin, yawed and tilted.
Eigen::Isometry3d randomFarBase(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(70.0 + 5.0 * u(rng), -70.0 + 5.0 * u(rng), 0.8 + 0.1 * u(rng));
  T.linear() = (Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

// The configuration displaced along generalized-velocity direction `k` by `h`: base
// position along a world axis, base orientation by a world-frame rotation exp(h e_k),
// or one joint.
void displace(int k, double h, Eigen::Isometry3d& base, Eigen::VectorXd& q) {
  if (k < 3) {
    base.translation()[k] += h;
  } else if (k < 6) {
    base.linear() =
        Eigen::AngleAxisd(h, Eigen::Vector3d::Unit(k - 3)).toRotationMatrix() * base.linear();
  } else {
    q[k - 6] += h;
  }
}

// Checks frameJacobian (every frame), pointJacobian and comJacobian against central
// differences of forwardKinematics at (base, q).
void checkJacobiansByFiniteDifferences(const KinematicModel& model, const Eigen::Isometry3d& base,
                                       const Eigen::VectorXd& q, double tol) {
  const int nv = model.nv();
  const double h = 1e-5;  // rounding at 100 m: ~1e-14 / 1e-5 = 1e-9; truncation ~h^2
  KinematicData data(model), plus(model), minus(model);
  ASSERT_TRUE(forwardKinematics(model, data, base, q));

  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> fd_frame(
      static_cast<size_t>(model.numFrames()), Eigen::Matrix<double, 6, Eigen::Dynamic>(6, nv));
  Eigen::Matrix<double, 3, Eigen::Dynamic> fd_com(3, nv);
  const Eigen::Vector3d point_in_frame(0.05, -0.02, 0.1);
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> fd_point(
      static_cast<size_t>(model.numFrames()), Eigen::Matrix<double, 3, Eigen::Dynamic>(3, nv));
  for (int k = 0; k < nv; ++k) {
    Eigen::Isometry3d base_p = base, base_m = base;
    Eigen::VectorXd q_p = q, q_m = q;
    displace(k, h, base_p, q_p);
    displace(k, -h, base_m, q_m);
    ASSERT_TRUE(forwardKinematics(model, plus, base_p, q_p));
    ASSERT_TRUE(forwardKinematics(model, minus, base_m, q_m));
    for (int f = 0; f < model.numFrames(); ++f) {
      const Eigen::Isometry3d& Tp = framePose(plus, f);
      const Eigen::Isometry3d& Tm = framePose(minus, f);
      auto& col = fd_frame[static_cast<size_t>(f)];
      col.col(k).head<3>() = (Tp.translation() - Tm.translation()) / (2 * h);
      col.col(k).tail<3>() = rotationLog(Tp.linear() * Tm.linear().transpose()) / (2 * h);
      fd_point[static_cast<size_t>(f)].col(k) = (Tp * point_in_frame - Tm * point_in_frame) / (2 * h);
    }
    fd_com.col(k) = (centerOfMass(plus) - centerOfMass(minus)) / (2 * h);
  }

  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, nv);
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp(3, nv);
  for (int f = 0; f < model.numFrames(); ++f) {
    ASSERT_TRUE(frameJacobian(model, data, f, J));
    const double err = (J - fd_frame[static_cast<size_t>(f)]).cwiseAbs().maxCoeff();
    EXPECT_LT(err, tol) << "frame " << model.frameNames()[static_cast<size_t>(f)] << "\nJ=\n"
                        << J << "\nfd=\n" << fd_frame[static_cast<size_t>(f)];
    ASSERT_TRUE(pointJacobian(model, data, f, point_in_frame, Jp));
    EXPECT_LT((Jp - fd_point[static_cast<size_t>(f)]).cwiseAbs().maxCoeff(), tol)
        << "point on frame " << model.frameNames()[static_cast<size_t>(f)];
  }
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jc(3, nv);
  ASSERT_TRUE(comJacobian(model, data, Jc));
  EXPECT_LT((Jc - fd_com).cwiseAbs().maxCoeff(), tol) << "Jcom=\n" << Jc << "\nfd=\n" << fd_com;
}

class FixtureKinematics : public ::testing::Test {
 protected:
  KinematicModel model = KinematicModel::fromUrdfFile(kFixture, "pelvis");
};

TEST_F(FixtureKinematics, CountsNamesAndDocumentedOrder) {
  EXPECT_EQ(model.numJoints(), 8);
  EXPECT_EQ(model.nv(), 14);
  EXPECT_EQ(model.numFrames(), 14);
  // Depth-first from the base, siblings by increasing joint name (upper case first):
  // pelvis's children joints L_hip_yaw < R_hip_pitch < arm_slide < imu_mount < neck_mount.
  const std::vector<std::string> frames{"pelvis", "L_hip",    "L_thigh",      "L_shin",
                                        "L_foot", "L_sole",   "R_thigh",      "R_thigh_lower",
                                        "R_shin", "arm_base", "hand",         "imu",
                                        "neck_base", "head"};
  EXPECT_EQ(model.frameNames(), frames);
  const std::vector<std::string> joints{"L_hip_yaw", "L_hip_roll", "L_knee", "R_hip_pitch",
                                        "R_knee",    "arm_slide",  "wrist",  "neck_yaw"};
  EXPECT_EQ(model.jointNames(), joints);
  EXPECT_EQ(model.baseFrameName(), "pelvis");
  EXPECT_EQ(model.frameIndex("head"), 13);
  EXPECT_EQ(model.frameIndex("nope"), -1);
  EXPECT_EQ(model.jointIndex("wrist"), 6);
  EXPECT_EQ(model.jointIndex("imu_mount"), -1);  // fixed joints are not joints
  EXPECT_EQ(model.frameParent(model.frameIndex("head")), model.frameIndex("neck_base"));
  EXPECT_EQ(model.frameJoint(model.frameIndex("neck_base")), -1);
  EXPECT_EQ(model.jointFrame(model.jointIndex("R_knee")), model.frameIndex("R_shin"));
  EXPECT_EQ(model.jointType(model.jointIndex("arm_slide")), KinematicModel::JointType::Prismatic);
}

TEST_F(FixtureKinematics, LimitsMassAndInertialsFromUrdf) {
  const int knee = model.jointIndex("L_knee");
  EXPECT_EQ(model.jointLower()[knee], 0.0);
  EXPECT_EQ(model.jointUpper()[knee], 2.1);
  EXPECT_EQ(model.jointVelocityLimit()[knee], 2.6);
  EXPECT_EQ(model.jointEffortLimit()[knee], 240.0);
  const int wrist = model.jointIndex("wrist");  // continuous
  EXPECT_TRUE(std::isinf(model.jointLower()[wrist]) && model.jointLower()[wrist] < 0);
  EXPECT_TRUE(std::isinf(model.jointUpper()[wrist]) && model.jointUpper()[wrist] > 0);
  EXPECT_EQ(model.jointEffortLimit()[wrist], 10.0);
  const int slide = model.jointIndex("arm_slide");
  EXPECT_EQ(model.jointLower()[slide], -0.1);
  EXPECT_EQ(model.jointUpper()[slide], 0.15);

  EXPECT_NEAR(model.totalMass(),
              6.5 + 0.05 + 1.1 + 2.0 + 1.8 + 0.7 + 2.1 + 0.4 + 1.8 + 0.9 + 0.3 + 1.2, 1e-12);
  EXPECT_NEAR(model.subtreeMass(model.frameIndex("R_thigh")), 2.1 + 0.4 + 1.8, 1e-12);
  EXPECT_EQ(model.frameMass(model.frameIndex("L_sole")), 0.0);

  const int pelvis = model.frameIndex("pelvis");
  EXPECT_TRUE(model.frameComLocal(pelvis).isApprox(Eigen::Vector3d(0.02, -0.01, 0.05)));
  Eigen::Matrix3d I;
  I << 0.05, 0.001, -0.002, 0.001, 0.04, 0.0005, -0.002, 0.0005, 0.03;
  const Eigen::Matrix3d R = rotationRpy(0.1, -0.2, 0.3);
  EXPECT_LT((model.frameInertiaLocal(pelvis) - R * I * R.transpose()).norm(), 1e-14);
  // Joint axes are normalised.
  EXPECT_TRUE(model.jointAxisLocal(model.jointIndex("L_hip_yaw"))
                  .isApprox(Eigen::Vector3d(0.3, -0.5, 2.0).normalized(), 1e-14));
  // rpy origins follow the URDF convention (fixed axes x, y, z).
  const Eigen::Isometry3d& placement = model.framePlacement(model.frameIndex("L_foot"));
  EXPECT_LT((placement.linear() - rotationRpy(0.1, -0.3, 0.05)).norm(), 1e-14);
  EXPECT_TRUE(placement.translation().isApprox(Eigen::Vector3d(0, 0, -0.34)));
}

TEST_F(FixtureKinematics, PosesFollowTheBaseRigidly) {
  std::mt19937 rng(7);
  KinematicData at_identity(model), far(model);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = randomJoints(model, rng);
    const Eigen::Isometry3d base = randomFarBase(rng);
    ASSERT_TRUE(forwardKinematics(model, at_identity, Eigen::Isometry3d::Identity(), q));
    ASSERT_TRUE(forwardKinematics(model, far, base, q));
    EXPECT_TRUE(framePose(far, 0).isApprox(base, 1e-15));
    for (int f = 0; f < model.numFrames(); ++f) {
      const Eigen::Isometry3d expected = base * framePose(at_identity, f);
      EXPECT_LT((framePose(far, f).matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    }
    EXPECT_LT((centerOfMass(far) - base * centerOfMass(at_identity)).norm(), 1e-12);
  }
}

TEST_F(FixtureKinematics, MoveBaseEqualsForwardKinematicsAtTheNewBase) {
  std::mt19937 rng(9);
  KinematicData moved(model), direct(model);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = randomJoints(model, rng);
    const Eigen::Isometry3d first = randomFarBase(rng);
    const Eigen::Isometry3d second = randomFarBase(rng);
    ASSERT_TRUE(forwardKinematics(model, moved, first, q));
    ASSERT_TRUE(moveBase(model, moved, second));
    ASSERT_TRUE(forwardKinematics(model, direct, second, q));
    for (int f = 0; f < model.numFrames(); ++f) {
      const auto fu = static_cast<size_t>(f);
      EXPECT_LT((framePose(moved, f).matrix() - framePose(direct, f).matrix()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((moved.subtree_mass_com_world[fu] - direct.subtree_mass_com_world[fu]).norm(), 1e-11);
    }
    for (int j = 0; j < model.numJoints(); ++j) {
      const auto ju = static_cast<size_t>(j);
      EXPECT_LT((moved.joint_axis_world[ju] - direct.joint_axis_world[ju]).norm(), 1e-12);
      EXPECT_LT((moved.joint_anchor_world[ju] - direct.joint_anchor_world[ju]).norm(), 1e-12);
    }
    EXPECT_LT((centerOfMass(moved) - centerOfMass(direct)).norm(), 1e-12);
    // The velocity functions read the moved data as they read a direct pass.
    Eigen::VectorXd v = Eigen::VectorXd::Random(model.nv());
    Eigen::Vector3d c1, c2;
    ASSERT_TRUE(comVelocity(model, moved, v, c1));
    ASSERT_TRUE(comVelocity(model, direct, v, c2));
    EXPECT_LT((c1 - c2).norm(), 1e-10);
  }
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_FALSE(moveBase(model, moved, bad));
}

TEST_F(FixtureKinematics, RevoluteJointRotatesItsSubtreeAboutItsAxisAndOnlyIt) {
  std::mt19937 rng(11);
  const Eigen::Isometry3d base = randomFarBase(rng);
  const Eigen::VectorXd q = randomJoints(model, rng);
  const int joint = model.jointIndex("L_hip_yaw");  // off-axis, non-unit axis in the URDF
  const double dq = 0.4;
  Eigen::VectorXd q2 = q;
  q2[joint] += dq;
  KinematicData d1(model), d2(model);
  ASSERT_TRUE(forwardKinematics(model, d1, base, q));
  ASSERT_TRUE(forwardKinematics(model, d2, base, q2));
  const Eigen::Isometry3d& child1 = framePose(d1, model.jointFrame(joint));
  const Eigen::Vector3d axis_world = child1.linear() * model.jointAxisLocal(joint);
  // The whole subtree turns by dq (not dq * |axis|) about the axis through the joint.
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(dq, axis_world).toRotationMatrix();
  motion.translation() = child1.translation() - motion.linear() * child1.translation();
  for (const char* name : {"L_hip", "L_thigh", "L_shin", "L_foot", "L_sole"}) {
    const int f = model.frameIndex(name);
    EXPECT_LT(((motion * framePose(d1, f)).matrix() - framePose(d2, f).matrix()).cwiseAbs().maxCoeff(),
              1e-12)
        << name;
  }
  for (const char* name : {"pelvis", "R_shin", "hand", "head", "imu"}) {
    const int f = model.frameIndex(name);
    EXPECT_TRUE(framePose(d1, f).isApprox(framePose(d2, f), 1e-15)) << name;
  }
}

TEST_F(FixtureKinematics, PrismaticJointTranslatesItsSubtreeAlongItsAxis) {
  std::mt19937 rng(13);
  const Eigen::Isometry3d base = randomFarBase(rng);
  const Eigen::VectorXd q = randomJoints(model, rng);
  const int joint = model.jointIndex("arm_slide");
  Eigen::VectorXd q2 = q;
  q2[joint] += 0.05;
  KinematicData d1(model), d2(model);
  ASSERT_TRUE(forwardKinematics(model, d1, base, q));
  ASSERT_TRUE(forwardKinematics(model, d2, base, q2));
  // Axis (1, 1, 0) in the joint frame, whose orientation is parent * origin rpy.
  const Eigen::Vector3d axis_world = framePose(d1, 0).linear() * rotationRpy(0.4, 0.2, -0.1) *
                                     Eigen::Vector3d(1, 1, 0).normalized();
  for (const char* name : {"arm_base", "hand"}) {
    const int f = model.frameIndex(name);
    EXPECT_LT((framePose(d2, f).translation() - framePose(d1, f).translation() - 0.05 * axis_world)
                  .norm(),
              1e-12);
    EXPECT_TRUE(framePose(d2, f).linear().isApprox(framePose(d1, f).linear(), 1e-15));
  }
}

TEST_F(FixtureKinematics, ComIsTheMassWeightedMeanOfLinkComs) {
  std::mt19937 rng(17);
  KinematicData data(model);
  for (int trial = 0; trial < 20; ++trial) {
    ASSERT_TRUE(forwardKinematics(model, data, randomFarBase(rng), randomJoints(model, rng)));
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double mass = 0.0;
    for (int f = 0; f < model.numFrames(); ++f) {
      sum += model.frameMass(f) * (framePose(data, f) * model.frameComLocal(f));
      mass += model.frameMass(f);
    }
    EXPECT_LT((centerOfMass(data) - sum / mass).norm(), 1e-12);
  }
}

TEST_F(FixtureKinematics, JacobiansMatchFiniteDifferencesFarFromOrigin) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 10; ++trial)
    checkJacobiansByFiniteDifferences(model, randomFarBase(rng), randomJoints(model, rng), 2e-8);
}

TEST_F(FixtureKinematics, VelocitiesEqualJacobianTimesVAndMatchIntegration) {
  std::mt19937 rng(29);
  std::normal_distribution<double> n(0.0, 1.0);
  KinematicData data(model), plus(model), minus(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv());
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jc(3, model.nv());
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Isometry3d base = randomFarBase(rng);
    const Eigen::VectorXd q = randomJoints(model, rng);
    Eigen::VectorXd v(model.nv());
    for (int i = 0; i < model.nv(); ++i) v[i] = n(rng);
    ASSERT_TRUE(forwardKinematics(model, data, base, q));
    // Integrating v forward and backward by h moves every frame by +-h J v.
    const double h = 1e-5;
    Eigen::Isometry3d base_p = base, base_m = base;
    Eigen::VectorXd q_p = q, q_m = q;
    ASSERT_TRUE(integrateConfiguration(model, base_p, q_p, v, h));
    ASSERT_TRUE(integrateConfiguration(model, base_m, q_m, v, -h));
    ASSERT_TRUE(forwardKinematics(model, plus, base_p, q_p));
    ASSERT_TRUE(forwardKinematics(model, minus, base_m, q_m));
    for (int f = 0; f < model.numFrames(); ++f) {
      Eigen::Matrix<double, 6, 1> vel;
      ASSERT_TRUE(frameJacobian(model, data, f, J));
      ASSERT_TRUE(frameVelocity(model, data, f, v, vel));
      EXPECT_LT((vel - J * v).norm(), 1e-12);
      Eigen::Matrix<double, 6, 1> fd;
      fd.head<3>() = (framePose(plus, f).translation() - framePose(minus, f).translation()) / (2 * h);
      fd.tail<3>() =
          rotationLog(framePose(plus, f).linear() * framePose(minus, f).linear().transpose()) /
          (2 * h);
      EXPECT_LT((vel - fd).norm(), 1e-7) << model.frameNames()[static_cast<size_t>(f)];
    }
    Eigen::Vector3d com_vel;
    ASSERT_TRUE(comJacobian(model, data, Jc));
    ASSERT_TRUE(comVelocity(model, data, v, com_vel));
    EXPECT_LT((com_vel - Jc * v).norm(), 1e-12);
    EXPECT_LT((com_vel - (centerOfMass(plus) - centerOfMass(minus)) / (2 * h)).norm(), 1e-7);
  }
}

TEST_F(FixtureKinematics, JacobianWritesIntoBlocksOfALargerMatrix) {
  // Whole-body IK stacks task Jacobians: a 6-row block of a bigger matrix must work.
  std::mt19937 rng(31);
  KinematicData data(model);
  ASSERT_TRUE(forwardKinematics(model, data, randomFarBase(rng), randomJoints(model, rng)));
  Eigen::MatrixXd stacked = Eigen::MatrixXd::Constant(12, model.nv(), 42.0);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv());
  ASSERT_TRUE(frameJacobian(model, data, model.frameIndex("L_sole"), stacked.middleRows<6>(3)));
  ASSERT_TRUE(frameJacobian(model, data, model.frameIndex("L_sole"), J));
  EXPECT_EQ(stacked.middleRows<6>(3), J);
  EXPECT_TRUE((stacked.topRows<3>().array() == 42.0).all());
  EXPECT_TRUE((stacked.bottomRows<3>().array() == 42.0).all());
}

TEST_F(FixtureKinematics, BadArgumentsReturnFalseAndTouchNothing) {
  KinematicData data(model);
  const Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  EXPECT_FALSE(forwardKinematics(model, data, base, Eigen::VectorXd::Zero(model.numJoints() + 1)));
  Eigen::VectorXd q_nan = Eigen::VectorXd::Zero(model.numJoints());
  q_nan[2] = std::nan("");
  EXPECT_FALSE(forwardKinematics(model, data, base, q_nan));
  ASSERT_TRUE(forwardKinematics(model, data, base, Eigen::VectorXd::Zero(model.numJoints())));
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv());
  EXPECT_FALSE(frameJacobian(model, data, -1, J));
  EXPECT_FALSE(frameJacobian(model, data, model.numFrames(), J));
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_wrong(6, model.nv() - 1);
  EXPECT_FALSE(frameJacobian(model, data, 0, J_wrong));
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jc(3, model.nv() + 2);
  EXPECT_FALSE(comJacobian(model, data, Jc));
  EXPECT_TRUE(J.isZero());

  const KinematicModel other = KinematicModel::fromUrdfString(R"(
    <robot name="one"><link name="a"><inertial><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>)",
                                                              "a");
  EXPECT_FALSE(forwardKinematics(other, data, base, Eigen::VectorXd::Zero(0)));
}

// --- init-time validation ---------------------------------------------------------

std::string thrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

const char* kTwoLinks = R"(<robot name="two">
  <link name="base"><inertial><mass value="%MASS%"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="arm"/>
  <joint name="j" type="%TYPE%"><parent link="base"/><child link="arm"/>
    <axis xyz="%AXIS%"/><limit lower="%LO%" upper="1" effort="1" velocity="1"/></joint>
</robot>)";

std::string twoLinks(const std::string& type, const std::string& mass = "1",
                     const std::string& axis = "0 0 1", const std::string& lower = "-1") {
  std::string s = kTwoLinks;
  for (auto [key, value] : {std::pair<std::string, std::string>{"%TYPE%", type},
                            {"%MASS%", mass}, {"%AXIS%", axis}, {"%LO%", lower}}) {
    s.replace(s.find(key), key.size(), value);
  }
  return s;
}

TEST(KinematicModelValidation, MissingFileThrowsNamingIt) {
  const std::string path = "/nonexistent/dir/robot_that_is_not_here.urdf";
  EXPECT_THROW(KinematicModel::fromUrdfFile(path, "pelvis"), std::runtime_error);
  EXPECT_NE(thrownMessage([&] { KinematicModel::fromUrdfFile(path, "pelvis"); }).find(path),
            std::string::npos);
}

TEST(KinematicModelValidation, UnknownBaseThrowsNamingItAndTheFile) {
  EXPECT_THROW(KinematicModel::fromUrdfFile(kFixture, "torso_xyz"), std::invalid_argument);
  const std::string msg = thrownMessage([] { KinematicModel::fromUrdfFile(kFixture, "torso_xyz"); });
  EXPECT_NE(msg.find("torso_xyz"), std::string::npos) << msg;
  EXPECT_NE(msg.find(kFixture), std::string::npos) << msg;
}

TEST(KinematicModelValidation, NonRootBaseThrowsNamingTheRoot) {
  EXPECT_THROW(KinematicModel::fromUrdfFile(kFixture, "L_foot"), std::invalid_argument);
  const std::string msg = thrownMessage([] { KinematicModel::fromUrdfFile(kFixture, "L_foot"); });
  EXPECT_NE(msg.find("L_foot"), std::string::npos) << msg;
  EXPECT_NE(msg.find("pelvis"), std::string::npos) << msg;
}

TEST(KinematicModelValidation, EmptyBaseMeansTheRoot) {
  EXPECT_EQ(KinematicModel::fromUrdfFile(kFixture, "").baseFrameName(), "pelvis");
}

TEST(KinematicModelValidation, RejectsUnsupportedJointsAndBadValues) {
  EXPECT_NO_THROW(KinematicModel::fromUrdfString(twoLinks("revolute"), "base"));
  for (const char* type : {"floating", "planar"}) {
    const std::string msg =
        thrownMessage([&] { KinematicModel::fromUrdfString(twoLinks(type), "base"); });
    EXPECT_NE(msg.find(type), std::string::npos) << msg;
    EXPECT_NE(msg.find("'j'"), std::string::npos) << msg;
  }
  const std::string massless =
      thrownMessage([] { KinematicModel::fromUrdfString(twoLinks("revolute", "0"), "base"); });
  EXPECT_NE(massless.find("no mass"), std::string::npos) << massless;
  const std::string zero_axis = thrownMessage(
      [] { KinematicModel::fromUrdfString(twoLinks("revolute", "1", "0 0 0"), "base"); });
  EXPECT_NE(zero_axis.find("zero axis"), std::string::npos) << zero_axis;
  const std::string inverted = thrownMessage(
      [] { KinematicModel::fromUrdfString(twoLinks("prismatic", "1", "1 0 0", "2"), "base"); });
  EXPECT_NE(inverted.find("limit"), std::string::npos) << inverted;
  EXPECT_THROW(KinematicModel::fromUrdfString("<robot name='x'><link", "base"), std::runtime_error);
}

// --- the real robot ---------------------------------------------------------------

TEST(Hrp4Kinematics, JacobiansMatchFiniteDifferences) {
  ASSERT_TRUE(fileExists(kHrp4)) << kHrp4 << " must be in the tree";
  const KinematicModel model = KinematicModel::fromUrdfFile(kHrp4, "");
  EXPECT_GT(model.numJoints(), 12);
  EXPECT_GT(model.totalMass(), 30.0);
  EXPECT_LT(model.totalMass(), 45.0);
  std::mt19937 rng(37);
  for (int trial = 0; trial < 5; ++trial)
    checkJacobiansByFiniteDifferences(model, randomFarBase(rng), randomJoints(model, rng), 2e-8);
}

// Frames given as offsets on links (RobotDescription::fixed_frames) are the URDF's own
// fixed links where they coincide: HRP-4's sole, F/T and IMU links rebuilt as offsets on
// their parents land on the same poses, with a turn too; the model gains one frame each
// and keeps its mass. A frame on a link that does not exist names the link and the key.
TEST(Hrp4Kinematics, FixedFramesAreTheLinksTheyReplace) {
  RobotDescription robot;
  robot.urdf_path = kHrp4;
  robot.base_link = "body";
  const auto frame = [](const std::string& key, const std::string& link, std::array<double, 3> xyz,
                        std::array<double, 3> rpy = {0.0, 0.0, 0.0}) {
    return FixedFrame{"softwalk_" + key, link, xyz, rpy, "frames." + key + " of the test"};
  };
  robot.fixed_frames = {frame("left_sole", "L_FOOT_LINK", {0.0, 0.0, -0.038}),
                        frame("right_ft_sensor", "R_FOOT_LINK", {0.0, 0.0, 0.0}),
                        frame("imu", "body", {-0.0325, 0.0, 0.1095}),
                        frame("turned", "body", {0.1, -0.2, 0.3}, {0.3, -0.2, 1.1})};
  const KinematicModel plain = KinematicModel::fromUrdfFile(kHrp4, "body");
  const KinematicModel model = KinematicModel::fromRobot(robot);
  EXPECT_EQ(model.numFrames(), plain.numFrames() + 4);
  EXPECT_EQ(model.numJoints(), plain.numJoints());
  EXPECT_NEAR(model.totalMass(), plain.totalMass(), 1e-12);
  std::mt19937 rng(5);
  const Eigen::Isometry3d base = randomFarBase(rng);
  Eigen::VectorXd q = randomJoints(plain, rng);
  Eigen::VectorXd q_model(model.numJoints());
  for (int j = 0; j < plain.numJoints(); ++j)
    q_model[model.jointIndex(plain.jointNames()[static_cast<size_t>(j)])] = q[j];
  KinematicData d_plain(plain), d_model(model);
  ASSERT_TRUE(forwardKinematics(plain, d_plain, base, q));
  ASSERT_TRUE(forwardKinematics(model, d_model, base, q_model));
  const auto pose = [](const KinematicModel& m, const KinematicData& d, const std::string& name) {
    const int f = m.frameIndex(name);
    EXPECT_GE(f, 0) << name;
    return f >= 0 ? framePose(d, f) : Eigen::Isometry3d::Identity();
  };
  for (const auto& [added, link] : std::vector<std::pair<std::string, std::string>>{
           {"softwalk_left_sole", "l_sole"}, {"softwalk_right_ft_sensor", "r_ankle_ft"}, {"softwalk_imu", "imu"}}) {
    const Eigen::Isometry3d a = pose(model, d_model, added), b = pose(plain, d_plain, link);
    EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-12) << added;
  }
  // The turned frame: URDF rpy is R = Rz(y) Ry(p) Rx(r), on the body.
  const Eigen::Isometry3d turned = pose(model, d_model, "softwalk_turned");
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())).toRotationMatrix();
  EXPECT_LT((turned.linear() - base.linear() * R).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((turned.translation() - base * Eigen::Vector3d(0.1, -0.2, 0.3)).norm(), 1e-12);
  EXPECT_LT((centerOfMass(d_model) - centerOfMass(d_plain)).norm(), 1e-12);

  RobotDescription bad = robot;
  bad.fixed_frames = {frame("imu", "NO_SUCH_LINK", {0.0, 0.0, 0.0})};
  try {
    KinematicModel::fromRobot(bad);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no link named \"NO_SUCH_LINK\""), std::string::npos) << msg;
    EXPECT_NE(msg.find("frames.imu"), std::string::npos) << msg;
  }
  bad.fixed_frames = {FixedFrame{"l_sole", "body", {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, "frames.x"}};
  EXPECT_THROW(KinematicModel::fromRobot(bad), std::invalid_argument);  // the URDF has l_sole
}

}  // namespace
}  // namespace softwalk
