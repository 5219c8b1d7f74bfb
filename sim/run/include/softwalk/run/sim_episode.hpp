// What softwalk-sim does with a scenario, as a function a test or a campaign tool can call
// in-process: one episode through the chosen backend, or with can.faults one episode per
// fault (the campaign), with the optional log, live telemetry and offscreen rendering.
#pragma once

#include "softwalk/run/sim_backends.hpp"

#include <csignal>
#include <string>
#include <vector>

namespace softwalk::run {

struct SimRunOptions {
  std::string scenario_path;  ///< the file the scenario came from (recorded in the log)
  std::vector<std::string> overrides;  ///< --set key=value applied to it (log and summary)
  uint64_t seed = 0;
  std::string hal = "mujoco";  ///< mujoco | can | lcm (sim_backends.hpp)
  bool open_loop = false;      ///< the paper's baseline: stabilizer off
  int fault = -1;              ///< with can.faults: only this episode; -1 every fault
  std::string log;             ///< LCM log file of every tick; empty: none
  bool log_timing = false;     ///< wall-clock tick durations in the log (not reproducible)
  std::string lcm_url;         ///< live telemetry; empty: none
  std::string render_dir;      ///< offscreen frames and walk.gif; empty: none
  double render_fps = 10.0;
  bool quiet = false;          ///< no progress on stderr
  std::string program = "softwalk-sim";  ///< prefix of its messages
  /// Set asynchronously (a signal handler) to a signal number: the episode ends at the next
  /// tick, its log closed whole, its summary `interrupted`. Null: never.
  const volatile std::sig_atomic_t* stop_signal = nullptr;
};

/// Runs `scenario` (validating the options against it: can.faults need hal can, --fault N
/// must name one, one recorded run at a time) and fills `summary`; `ok` is completion, or
/// for faults every fault detected and ended in its documented safe state. Returns -1, or
/// the exit code of an error it reported on stderr (kExitUsage, kExitFailed).
int runScenario(const sim::SimScenario& scenario, const SimRunOptions& options, JsonSummary& summary, bool& ok);

}  // namespace softwalk::run
