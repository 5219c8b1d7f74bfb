#include "softwalk/sim/mujoco_scenario.hpp"

namespace softwalk::hal {

MujocoHalOptions mujocoHalOptions(const sim::SimScenario& scenario, uint64_t seed) {
  MujocoHalOptions o;
  o.robot = scenario.robot;
  o.world = scenario.world;
  o.world.gravel.seed = seed + 1;  // any seed, 0 included, gives a valid stone bed
  o.noise = scenario.sensor_noise;
  o.noise.seed = seed;
  return o;
}

}  // namespace softwalk::hal
