#include "mujoco_backend.hpp"

#include "softwalk/hal/mujoco_scenario.hpp"

#include <limits>

namespace softwalk::robot {

std::unique_ptr<hal::MujocoHal> makeMujocoHal(config::YamlReader& options, const Scenario& scenario) {
  const int seed = options.getInt("seed", 0, 0, std::numeric_limits<int>::max());
  options.finish();

  // The same robot and world as softwalk-sim builds for the scenario and seed, so that a
  // desk test runs what the simulator validated.
  const hal::MujocoHalOptions o = hal::mujocoHalOptions(scenario, static_cast<uint64_t>(seed));
  return std::make_unique<hal::MujocoHal>(o);
}

hal::HalStatus placeOnGround(hal::MujocoHal& sim, const KinematicModel& model,
                             const RobotDescription& robot, const Eigen::VectorXd& q) {
  return sim.setInitialStateOnGround(hal::baseOnGround(model, robot, q), q);
}

}  // namespace softwalk::robot
