// The MuJoCo HAL as a backend of the robot runner, for desk tests: the scenario's world
// simulated one control period per write(), the runner pacing the ticks in real time.
#pragma once

#include "yaml_reader.hpp"

#include "softwalk/config.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <Eigen/Core>

#include <memory>

namespace softwalk::robot {

/// Builds the MuJoCo HAL for `scenario` (its terrain, soles and sensor noise). Reads the
/// backend's keys from the `hal:` mapping (`seed`) and rejects the others (ConfigError).
std::unique_ptr<hal::MujocoHal> makeMujocoHal(config::YamlReader& options, const Scenario& scenario);

/// Puts the robot in posture q with the feet centred on the world origin and the lower
/// foot's contact points on the terrain under it, as softwalk-sim does. Between
/// configure() and activate().
hal::HalStatus placeOnGround(hal::MujocoHal& sim, const KinematicModel& model,
                             const RobotDescription& robot, const Eigen::VectorXd& q);

}  // namespace softwalk::robot
