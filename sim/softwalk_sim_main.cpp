// softwalk-sim: runs a scenario with the controller in the loop, in lockstep, and writes a
// summary. The controller reaches the simulated robot through the safety filter and one of
// the HALs: the MuJoCo HAL directly, the CAN HAL over socketpairs to the servo emulator
// (--hal can), or the LCM HAL to the simulator as its bridge (--hal lcm). A scenario with
// can.faults runs one episode per fault and judges each. The episode itself is the run
// library's (softwalk/run/episode.hpp); this file parses the command line and reports.
//
// Exit codes: 0 the scenario completed, 1 the run failed (the robot fell or the HAL
// failed), 2 usage or configuration error, 128 + N stopped by signal N (SIGINT 130,
// SIGTERM 143) with the log and the summary written up to it.
#include "softwalk/run/sim_backends.hpp"
#include "softwalk/run/sim_episode.hpp"
#include "softwalk/sim/scenario.hpp"

#include <CLI/CLI.hpp>

#include <signal.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace run = softwalk::run;
using run::kExitCompleted;
using run::kExitFailed;
using run::kExitUsage;

/// The configuration data: beside an installed binary (<prefix>/share/softwalk/config),
/// else the source tree it was built from.
std::string defaultConfigDir() {
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    exe[n] = '\0';
    std::string dir(exe);
    dir = dir.substr(0, dir.find_last_of('/'));
    const std::string installed = dir + "/../share/softwalk/config";
    if (std::ifstream(installed + "/scenarios/standing.yaml")) return installed;
  }
  return SOFTWALK_DEFAULT_CONFIG_DIR;
}

struct Options {
  std::string scenario = defaultConfigDir() + "/scenarios/standing.yaml";
  std::vector<std::string> overrides;
  unsigned long long seed = 0;
  std::string summary;
  bool quiet = false;
  bool open_loop = false;
  std::string log;
  bool log_timing = false;
  std::string lcm_url;
  std::string render_dir;
  double render_fps = 10.0;
  std::string hal = "mujoco";
  int fault = -1;
  std::string bridge_url;
  int bridge_watchdog_periods = 10;
};

int fail(const std::string& message, int code) {
  std::cerr << "softwalk-sim: " << message << "\n";
  return code;
}

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void recordStopSignal(int signal_number) { g_stop_signal = signal_number; }

/// SIGINT and SIGTERM end the episode at its next tick (the log closed whole, the summary
/// `interrupted`) instead of killing the process mid-write; SA_RESETHAND: a second one kills.
void stopOnSignals() {
  struct sigaction action {};
  action.sa_handler = recordStopSignal;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  for (const int signal_number : {SIGINT, SIGTERM}) ::sigaction(signal_number, &action, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{
      "softwalk-sim: run a scenario with the softwalk controller in the loop (MuJoCo, lockstep).\n"
      "Exit codes: 0 completed (fault campaign: every fault as documented), 1 failed (fell, HAL\n"
      "error, a fault not detected or not ending in its safe state), 2 usage or configuration error,\n"
      "128 + N stopped by signal N (SIGINT 130, SIGTERM 143: the log and the summary are written up\n"
      "to the signal, the summary says \"interrupted\"; a second signal kills)."};
  app.add_option("--scenario", opt.scenario, "Scenario YAML (config/scenarios/*.yaml)")
      ->capture_default_str();
  app.add_option("--set", opt.overrides,
                 "KEY=VALUE: change one scenario key before the run, e.g. --set walk.ssp_s=0.7 or "
                 "--set 'plant.mass_scale=1.1' (KEY a dotted path, list elements as key[i]; VALUE "
                 "YAML); repeatable; recorded in the log and the summary")
      ->take_all()
      ->allow_extra_args(false);
  app.add_option("--seed", opt.seed, "Seed for everything random in the scenario")
      ->capture_default_str();
  app.add_option("--summary", opt.summary, "Write the run summary as JSON to FILE ('-' for stdout)");
  app.add_flag("--open-loop", opt.open_loop,
               "Stabilizer off: WPG references straight to the whole-body kinematics (the "
               "paper's baseline)");
  app.add_option("--log", opt.log,
                 "Write the telemetry of every tick as an LCM event log to FILE (simulated time "
                 "stamps; the same scenario and seed give the same file)");
  app.add_flag("--log-timing", opt.log_timing,
               "Also put the wall-clock tick durations in the log (then it is not reproducible)");
  app.add_option("--lcm-url", opt.lcm_url,
                 "Publish the telemetry live on this LCM URL while the simulation runs, e.g. "
                 "'udpm://239.255.76.67:7667?ttl=0' (watch it with tools/lcm-spy)");
  app.add_option("--render", opt.render_dir,
                 "Write offscreen-rendered PNG frames of the run and walk.gif to DIR (a camera "
                 "following the robot; the simulation is the same with or without it)");
  app.add_option("--render-fps", opt.render_fps, "Frames per second of simulated time for --render")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 200.0));
  app.add_flag("--quiet,-q", opt.quiet, "No progress output");
  app.add_option("--hal", opt.hal,
                 "How the controller reaches the simulated robot: mujoco (the simulator's HAL "
                 "directly), can (the SocketCAN HAL over socketpairs to emulated servos, "
                 "hal/can/PROTOCOL.md), lcm (the LCM HAL to the simulator as its bridge)")
      ->capture_default_str()
      ->check(CLI::IsMember({"mujoco", "can", "lcm"}));
  app.add_option("--fault", opt.fault,
                 "With a scenario listing can.faults: run only the episode of fault N (0-based); "
                 "default: every fault, one episode each")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--bridge", opt.bridge_url,
                 "Run only the simulator, as the LCM bridge of a controller in another process "
                 "(softwalk-robot, hal.kind lcm) on this LCM URL, e.g. tcpq://127.0.0.1:7700");
  app.add_option("--bridge-watchdog-periods", opt.bridge_watchdog_periods,
                 "With --bridge: control periods without a command before the bridge holds the "
                 "servos itself")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  softwalk::sim::SimScenario scenario;
  try {
    scenario = softwalk::sim::loadSimScenario(opt.scenario, opt.overrides);
  } catch (const softwalk::ConfigError& e) {
    return fail(e.what(), kExitUsage);
  }
  if (!opt.bridge_url.empty()) {
    if (opt.bridge_url.find("://") == std::string::npos)
      return fail("--bridge " + opt.bridge_url + ": expected an LCM URL such as tcpq://127.0.0.1:7700", kExitUsage);
    run::BridgeOptions bo;
    bo.url = opt.bridge_url;
    bo.seed = opt.seed;
    bo.watchdog_periods = opt.bridge_watchdog_periods;
    bo.quiet = opt.quiet;
    bo.summary_path = opt.summary;
    return run::runSimulatorBridge(scenario, bo);
  }
  run::SimRunOptions ro;
  ro.scenario_path = opt.scenario;
  ro.overrides = opt.overrides;
  ro.seed = opt.seed;
  ro.hal = opt.hal;
  ro.open_loop = opt.open_loop;
  ro.fault = opt.fault;
  ro.log = opt.log;
  ro.log_timing = opt.log_timing;
  ro.lcm_url = opt.lcm_url;
  ro.render_dir = opt.render_dir;
  ro.render_fps = opt.render_fps;
  ro.quiet = opt.quiet;
  ro.stop_signal = &g_stop_signal;
  stopOnSignals();
  run::JsonSummary summary;
  bool ok = false;
  if (const int code = run::runScenario(scenario, ro, summary, ok); code >= 0) return code;
  if (!opt.summary.empty()) {
    std::string error;
    if (!summary.write(opt.summary, error)) return fail(error, kExitFailed);
  }
  if (g_stop_signal != 0) return 128 + g_stop_signal;
  return ok ? kExitCompleted : kExitFailed;
}
