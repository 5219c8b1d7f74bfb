// WholeBodyIk::solve() allocates nothing once initialised: walking-like ticks (1-2
// iterations), violent and unreachable targets (active set, rejected steps, retries) and
// invalid input, 10,000 solves in all.
#include "alloc_counter.hpp"

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/whole_body_ik.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace softwalk::test {
namespace {

TEST(Allocations, WholeBodyIkSolve) {
  const RobotDescription robot =
      loadRobotDescription(std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
  WholeBodyIk ik;
  ik.init(model, robot, WholeBodyIkConfig{});

  // Targets of half-sitting, 100 m away and yawed, torso and pelvis upright.
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(70.0, -70.0, 0.75);
  base.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::VectorXd q = ik.halfSitting();
  KinematicData data(model);
  ASSERT_TRUE(forwardKinematics(model, data, base, q));
  WholeBodyIkTargets stand;
  stand.sole_pose_world = {framePose(data, ik.soleFrame(Side::Left)),
                           framePose(data, ik.soleFrame(Side::Right))};
  stand.com_pos_world = centerOfMass(data);
  stand.torso_orientation_world = uprightOrientationBetween(
      stand.sole_pose_world[0].linear(), stand.sole_pose_world[1].linear());
  stand.pelvis_orientation_world = stand.torso_orientation_world;
  const Eigen::VectorXd posture = ik.halfSitting();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  WholeBodyIkTargets t = stand;
  std::size_t converged = 0;

  CountAllocations scope;
  for (int k = 0; k < 10000; ++k) {
    t = stand;
    if (k < 6000) {  // walking-like: COM sways 5 cm, right foot lifts 5 cm
      const double phase = 2.0 * M_PI * k / 400.0;
      t.com_pos_world += base.linear() * Eigen::Vector3d(0.0, 0.025 * (1.0 - std::cos(phase)), 0.0);
      const double lift = std::max(0.0, std::sin(phase));
      t.sole_pose_world[1].translation().z() += 0.05 * lift;
      t.in_contact[1] = lift <= 0.0;
      t.posture = (k % 2 == 0) ? &posture : nullptr;
    } else if (k < 9900) {  // random, one in three far out of reach
      const double reach = (k % 3 == 0) ? 0.8 : 0.1;
      for (auto& X : t.sole_pose_world) {
        X.translation() += reach * Eigen::Vector3d(u(rng), u(rng), u(rng));
        X.linear() = Eigen::AngleAxisd(reach * u(rng), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                     X.linear();
      }
      t.com_pos_world += reach * Eigen::Vector3d(u(rng), u(rng), u(rng));
    } else {  // invalid input
      t.com_pos_world.x() = std::nan("");
    }
    const WholeBodyIkResult r = ik.solve(t, base, q);
    converged += r.converged() ? 1 : 0;
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GT(converged, 5000u);  // the walking part was tracked
  EXPECT_TRUE(q.allFinite());
}

}  // namespace
}  // namespace softwalk::test
