// The simulated robot of a scenario, the same for every program that runs one
// (softwalk-sim, its LCM bridge mode, softwalk-robot's desk test): its world, soles,
// sensor noise and where it stands at the start.
#pragma once

#include "softwalk/config.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <Eigen/Geometry>

#include <cstdint>

namespace softwalk::hal {

/// The MuJoCo HAL options of `scenario`: terrain, soles and sensor noise. Everything random
/// derives from `seed` (the gravel bed from seed + 1, so that any seed gives a valid bed).
MujocoHalOptions mujocoHalOptions(const Scenario& scenario, uint64_t seed);

/// What every softwalk program tells its HAL at init: the model's joints, the robot's F/T
/// sensor frames (left, right) and IMU frame, the scenario's control period.
HalDescription halDescription(const KinematicModel& model, const Scenario& scenario);

/// The base pose that puts the lower sole at z = 0 in posture q with the feet centred on
/// the world origin (MujocoHal::setInitialStateOnGround() then puts the contact points on
/// the terrain under them).
Eigen::Isometry3d baseOnGround(const KinematicModel& model, const RobotDescription& robot,
                               const Eigen::VectorXd& q);

}  // namespace softwalk::hal
