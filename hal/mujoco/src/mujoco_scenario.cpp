#include "softwalk/hal/mujoco_scenario.hpp"

#include <algorithm>

namespace softwalk::hal {

namespace {

sim::WorldOptions worldOptions(const Scenario& sc, uint64_t seed) {
  sim::WorldOptions w;
  w.timestep_s = sc.timing.physics_step_s;
  switch (sc.terrain.kind) {
    case TerrainKind::Flat: w.terrain = sim::TerrainKind::Flat; break;
    case TerrainKind::Plank: w.terrain = sim::TerrainKind::Plank; break;
    case TerrainKind::Gravel: w.terrain = sim::TerrainKind::Gravel; break;
    case TerrainKind::PlankToGravel: w.terrain = sim::TerrainKind::PlankToGravel; break;
  }
  const TerrainConfig& t = sc.terrain;
  w.plank.thickness_m = t.plank_thickness_m;
  w.plank.x_min_m = t.plank_x_min_m;
  w.plank.x_max_m = t.plank_x_max_m;
  w.gravel.seed = seed + 1;  // any seed, 0 included, gives a valid stone bed
  w.gravel.x_min_m = t.gravel_x_min_m;
  w.gravel.x_max_m = t.gravel_x_max_m;
  w.gravel.y_min_m = t.gravel_y_min_m;
  w.gravel.y_max_m = t.gravel_y_max_m;
  w.gravel.stone_diameter_min_m = t.stone_diameter_min_m;
  w.gravel.stone_diameter_max_m = t.stone_diameter_max_m;
  w.gravel.mean_height_m = t.gravel_mean_height_m;
  w.gravel.top_spread_m = t.gravel_top_spread_m;
  if (sc.soles.kind == SoleKind::Soft) {
    w.sole = sim::SoleKind::SoftPads;
    w.soft_sole.young_modulus_Pa = sc.soles.young_modulus_Pa;
    w.soft_sole.poisson_ratio = sc.soles.poisson_ratio;
    w.soft_sole.thickness_m = sc.soles.thickness_m;
    w.soft_sole.pads_x = sc.soles.pads_x;
    w.soft_sole.pads_y = sc.soles.pads_y;
  }
  return w;
}

}  // namespace

MujocoHalOptions mujocoHalOptions(const Scenario& scenario, uint64_t seed) {
  MujocoHalOptions o;
  o.robot = scenario.robot;
  o.world = worldOptions(scenario, seed);
  const SensorNoiseConfig& n = scenario.sensor_noise;
  SensorNoiseOptions& noise = o.noise;
  noise.seed = seed;
  noise.joint_position_std_rad = n.joint_position_std_rad;
  noise.joint_velocity_std_radps = n.joint_velocity_std_radps;
  noise.ft_force_std_N = n.ft_force_std_N;
  noise.ft_torque_std_Nm = n.ft_torque_std_Nm;
  noise.ft_force_bias_std_N = n.ft_force_bias_std_N;
  noise.ft_torque_bias_std_Nm = n.ft_torque_bias_std_Nm;
  noise.imu_gyro_std_radps = n.imu_gyro_std_radps;
  noise.imu_gyro_bias_std_radps = n.imu_gyro_bias_std_radps;
  noise.imu_orientation_std_rad = n.imu_orientation_std_rad;
  noise.imu_accel_std_mps2 = n.imu_accel_std_mps2;
  return o;
}

HalDescription halDescription(const KinematicModel& model, const Scenario& scenario) {
  HalDescription desc;
  desc.joint_names = model.jointNames();
  desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left, scenario.robot.ft_sensor_frames.right};
  desc.imu_frame = scenario.robot.imu_frame;
  desc.control_period_s = scenario.timing.control_period_s;
  return desc;
}

Eigen::Isometry3d baseOnGround(const KinematicModel& model, const RobotDescription& robot,
                               const Eigen::VectorXd& q) {
  KinematicData data(model);
  forwardKinematics(model, data, Eigen::Isometry3d::Identity(), q);
  const Eigen::Vector3d left = framePose(data, model.frameIndex(robot.sole_frames.left)).translation();
  const Eigen::Vector3d right = framePose(data, model.frameIndex(robot.sole_frames.right)).translation();
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d mid = 0.5 * (left + right);
  base.translation() = Eigen::Vector3d(-mid.x(), -mid.y(), -std::min(left.z(), right.z()));
  return base;
}

}  // namespace softwalk::hal
