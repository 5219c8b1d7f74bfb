// The simulated robot of a scenario, the same for every program that runs one
// (softwalk-sim, its LCM bridge mode, softwalk-robot's desk test): its world, soles and
// sensor noise for a seed.
#pragma once

#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/sim/scenario.hpp"

#include <cstdint>

namespace softwalk::hal {

/// The MuJoCo HAL options of `scenario`: terrain, soles and sensor noise. Everything random
/// derives from `seed` (the gravel bed from seed + 1, so that any seed gives a valid bed).
MujocoHalOptions mujocoHalOptions(const sim::SimScenario& scenario, uint64_t seed);

}  // namespace softwalk::hal
