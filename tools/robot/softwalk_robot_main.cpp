// softwalk-robot: runs the controller against a HAL backend in real time, paced on an
// absolute clock, until SIGINT, SIGTERM or the configured duration; then commands the safe
// state for a number of ticks and deactivates.
//
// Exit codes: 0 clean stop, 1 failure (HAL error, safety trip, controller failsafe, the
// simulated robot fell), 2 usage or configuration error (including a required real-time
// step that is not permitted).
//
// Unlike softwalk-sim, nothing here is lockstep: the loop sleeps to absolute release times
// (Pacer) and counts the ticks that end late, or, with pacing.mode state_triggered over LCM,
// runs on the bridge's clock: each of its states releases a tick (StateTrigger), and a state
// that misses its deadline is counted and ticked on the last state. With the MuJoCo backend the physics advances
// one control period per write(), so a desk test behaves as the robot would if the
// computer kept up, and the overrun count says whether it did.
#include "runner.hpp"
#include "runner_config.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

namespace {

constexpr int kExitUsage = 2;

}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  CLI::App app{
      "softwalk-robot: run the softwalk controller on a robot through a HAL backend, in real time "
      "(absolute-time pacing, or with pacing.mode state_triggered over LCM each tick released by the "
      "bridge's state; optional mlockall / SCHED_FIFO / CPU affinity). SIGINT or SIGTERM: "
      "safe state (damped hold) for stop.hold_ticks ticks, then the servos are deactivated.\n"
      "Exit codes: 0 clean stop, 1 failure (HAL error, safety trip, failsafe, fall), 2 usage or "
      "configuration error."};
  app.add_option("--config", config_path, "Runner YAML (config/runner/*.yaml, keys in its README)")
      ->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  softwalk::robot::RunnerConfig rc;
  try {
    rc = softwalk::robot::loadRunnerConfig(config_path);
  } catch (const softwalk::ConfigError& e) {
    std::fprintf(stderr, "softwalk-robot: %s\n", e.what());
    return kExitUsage;
  }
  return softwalk::robot::runRobot(rc, config_path);
}
