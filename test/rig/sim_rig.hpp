// The test rig: a scenario's controller against its simulated robot, built, brought up and
// activated through the run library exactly as softwalk-sim does it (safety filter
// included). Tests, allocation counts and benchmarks use it instead of wiring a controller
// and a MuJoCo HAL by hand.
#pragma once

#include "softwalk/run/control_loop.hpp"
#include "softwalk/run/sim_backends.hpp"
#include "softwalk/sim/scenario.hpp"

#include <memory>
#include <string>

namespace softwalk::test {

/// SOFTWALK_CONFIG_DIR + "/" + relative (the repository's config/).
std::string configPath(const std::string& relative);

struct SimRig {
  /// Loads the scenario (a path relative to config/, e.g. "scenarios/paper_flat.yaml");
  /// change `scenario` before start() to vary it.
  explicit SimRig(const std::string& scenario_file);

  /// Builds the controller and the backend `hal` (mujoco, can, lcm) for `seed`, brings them
  /// up behind the safety filter and activates. False with `error` set when anything fails.
  bool start(const std::string& hal = "mujoco", uint64_t seed = 0);

  hal::MujocoHal& simulator() { return backend->simulator(); }
  Controller& controller() { return loop.controller(); }

  sim::SimScenario scenario;
  std::unique_ptr<run::SimBackend> backend;  // before the loop: its filter wraps the backend
  run::ControlLoop loop;
  std::string error;
};

}  // namespace softwalk::test
