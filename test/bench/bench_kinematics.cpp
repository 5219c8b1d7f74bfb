#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace softwalk;

void BM_ForwardKinematicsAndJacobians(benchmark::State& st) {
  const RobotDescription robot =
      loadRobotDescription(std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
  KinematicData data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(model.numJoints(), 0.1);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv());
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jcom(3, model.nv());
  const int sole = model.frameIndex(robot.sole_frames.left);
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  for (auto _ : st) {
    forwardKinematics(model, data, base, q);
    frameJacobian(model, data, sole, J);
    comJacobian(model, data, Jcom);
    benchmark::DoNotOptimize(J.data());
    benchmark::DoNotOptimize(Jcom.data());
  }
}
BENCHMARK(BM_ForwardKinematicsAndJacobians);

}  // namespace
