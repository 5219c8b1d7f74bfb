#include "hal_factory.hpp"

#include "softwalk/run/hardware_backends.hpp"
#if SOFTWALK_ROBOT_HAS_MUJOCO
#include "softwalk/run/sim_backends.hpp"
#endif

#include <limits>

namespace softwalk::robot {

std::unique_ptr<run::Backend> makeBackend(const HalConfig& config, const sim::SimScenario& scenario,
                                          const KinematicModel& model) {
  config::YamlReader options = config.options;  // each backend reads its keys, then finish()
  switch (config.kind) {
    case HalKind::Mujoco: {
#if SOFTWALK_ROBOT_HAS_MUJOCO
      // The same robot and world as softwalk-sim builds for the scenario and seed, so that a
      // desk test runs what the simulator validated; the physics advances one control period
      // per write().
      const int seed = options.getInt("seed", 0, 0, std::numeric_limits<int>::max());
      options.finish();
      return run::makeSimBackend("mujoco", scenario, static_cast<uint64_t>(seed), model);
#else
      (void)model;
      options.fail("kind", "can or lcm (this softwalk-robot was built with SOFTWALK_ROBOT_MUJOCO=OFF)",
                   "\"mujoco\"");
#endif
    }
    case HalKind::Lcm: return run::makeLcmBackend(options);
    case HalKind::Can: return run::makeCanBackend(options, scenario);
  }
  options.fail("kind", "mujoco, can or lcm", std::string("\"") + toString(config.kind) + "\"");
}

}  // namespace softwalk::robot
