#include "sim_rig.hpp"

namespace softwalk::test {

std::string configPath(const std::string& relative) { return std::string(SOFTWALK_CONFIG_DIR) + "/" + relative; }

SimRig::SimRig(const std::string& scenario_file) : scenario(sim::loadSimScenario(configPath(scenario_file))) {}

bool SimRig::start(const std::string& hal, uint64_t seed) {
  run::RunError e;
  if (!loop.build(scenario, scenario.controller, e)) {
    error = e.message;
    return false;
  }
  backend = run::makeSimBackend(hal, scenario, seed, loop.model());
  if (!loop.bringUp(*backend, hal::SafetyFilterConfig{}, e) || !loop.activate(e)) {
    error = e.message;
    return false;
  }
  return true;
}

}  // namespace softwalk::test
